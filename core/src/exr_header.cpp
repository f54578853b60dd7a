// fpc::ExrHeader (a shared Imf::Header) and the helpers the EXR reader and writers share.
#include "exr_header_pvt.h"

#include <fpc/deep_image.h>

#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfBoxAttribute.h>
#include <OpenEXR/ImfChannelListAttribute.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfLineOrderAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfPreviewImageAttribute.h>
#include <OpenEXR/ImfRationalAttribute.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>

#include <algorithm>
#include <cstring>
#include <iterator>
#include <mutex>
#include <new>
#include <sstream>
#include <thread>

FPC_NAMESPACE_BEGIN

ExrHeader::ExrHeader() = default;
ExrHeader::~ExrHeader() = default;
ExrHeader::ExrHeader(const ExrHeader&) = default;
ExrHeader& ExrHeader::operator=(const ExrHeader&) = default;
ExrHeader::ExrHeader(std::shared_ptr<const Impl> impl) : m_impl(std::move(impl)) {}

namespace {

// Value printers for describe(), one per attribute value type.
void print(std::ostream& os, const std::string& v)
{
    os << '"' << v << '"';
}
void print(std::ostream& os, int v)
{
    os << v;
}
void print(std::ostream& os, float v)
{
    os << v;
}
void print(std::ostream& os, double v)
{
    os << v;
}
template <class T> void print(std::ostream& os, const Imath::Vec2<T>& v)
{
    os << v;
}
template <class T> void print(std::ostream& os, const Imath::Vec3<T>& v)
{
    os << v;
}
template <class V> void print(std::ostream& os, const Imath::Box<V>& b)
{
    os << b.min << " - " << b.max;
}
template <class M> void print_matrix(std::ostream& os, const M& m, int n)
{
    os << '(';
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c)
            os << m[r][c] << (c + 1 < n ? " " : (r + 1 < n ? "; " : ")"));
}
template <class T> void print(std::ostream& os, const Imath::Matrix33<T>& m)
{
    print_matrix(os, m, 3);
}
template <class T> void print(std::ostream& os, const Imath::Matrix44<T>& m)
{
    print_matrix(os, m, 4);
}
void print(std::ostream& os, const Imf::Chromaticities& c)
{
    os << "red " << c.red << " green " << c.green << " blue " << c.blue << " white " << c.white;
}
void print(std::ostream& os, Imf::Compression c)
{
    os << detail::compression_name(c);
}
void print(std::ostream& os, Imf::LineOrder o)
{
    os << (o == Imf::INCREASING_Y   ? "increasing y"
           : o == Imf::DECREASING_Y ? "decreasing y"
                                    : "random y");
}
void print(std::ostream& os, Imf::DeepImageState s)
{
    os << to_string(DeepState(s));
}
void print(std::ostream& os, Imf::Envmap e)
{
    os << (e == Imf::ENVMAP_LATLONG ? "latlong" : "cube");
}
void print(std::ostream& os, const Imf::Rational& r)
{
    os << r.n << '/' << r.d;
}
void print(std::ostream& os, const Imf::TileDescription& t)
{
    os << t.xSize << 'x' << t.ySize
       << (t.mode == Imf::ONE_LEVEL       ? " single level"
           : t.mode == Imf::MIPMAP_LEVELS ? " mipmap"
                                          : " ripmap");
}
void print(std::ostream& os, const Imf::PreviewImage& p)
{
    os << p.width() << 'x' << p.height();
}
void print(std::ostream& os, const Imf::ChannelList& channels)
{
    const char* sep = "";
    for (auto it = channels.begin(); it != channels.end(); ++it, sep = ", ")
        os << sep << it.name() << ' ' << to_string(PixelType(it.channel().type));
}
template <class T> void print(std::ostream& os, const std::vector<T>& values)
{
    os << '[';
    for (size_t i = 0; i < values.size(); ++i) {
        os << (i ? ", " : "");
        print(os, values[i]);
    }
    os << ']';
}

template <class A> bool print_if(std::ostream& os, const Imf::Attribute& attr)
{
    const auto* typed = dynamic_cast<const A*>(&attr);
    if (typed)
        print(os, typed->value());
    return typed != nullptr;
}

// The value of an attribute as text; empty for types without a printer (idmanifest, opaque, ...).
std::string attribute_value(const Imf::Attribute& a)
{
    using namespace Imf;
    std::ostringstream os;
    os.precision(7);
    print_if<StringAttribute>(os, a) || print_if<IntAttribute>(os, a) ||
        print_if<FloatAttribute>(os, a) || print_if<DoubleAttribute>(os, a) ||
        print_if<V2iAttribute>(os, a) || print_if<V2fAttribute>(os, a) ||
        print_if<V2dAttribute>(os, a) || print_if<V3iAttribute>(os, a) ||
        print_if<V3fAttribute>(os, a) || print_if<V3dAttribute>(os, a) ||
        print_if<Box2iAttribute>(os, a) || print_if<Box2fAttribute>(os, a) ||
        print_if<M33fAttribute>(os, a) || print_if<M33dAttribute>(os, a) ||
        print_if<M44fAttribute>(os, a) || print_if<M44dAttribute>(os, a) ||
        print_if<ChromaticitiesAttribute>(os, a) || print_if<CompressionAttribute>(os, a) ||
        print_if<LineOrderAttribute>(os, a) || print_if<DeepImageStateAttribute>(os, a) ||
        print_if<EnvmapAttribute>(os, a) || print_if<RationalAttribute>(os, a) ||
        print_if<TileDescriptionAttribute>(os, a) || print_if<PreviewImageAttribute>(os, a) ||
        print_if<ChannelListAttribute>(os, a) || print_if<StringVectorAttribute>(os, a) ||
        print_if<FloatVectorAttribute>(os, a);
    return os.str();
}

// Attributes that describe how pixels are stored; writers derive them from the image.
bool is_storage_attribute(const char* name)
{
    static const char* const names[] = {
        "channels", "compression", "dataWindow", "displayWindow",  "lineOrder",         "tiles",
        "type",     "version",     "chunkCount", "deepImageState", "maxSamplesPerPixel"};
    return std::any_of(std::begin(names), std::end(names),
                       [name](const char* n) { return std::strcmp(n, name) == 0; });
}

std::string one_line(std::string text)
{
    std::replace(text.begin(), text.end(), '\n', ' ');
    std::replace(text.begin(), text.end(), '\r', ' ');
    while (!text.empty() && text.back() == ' ')
        text.pop_back();
    return text;
}

} // namespace

std::vector<std::pair<std::string, std::string>> ExrHeader::describe() const
{
    std::vector<std::pair<std::string, std::string>> out;
    if (!m_impl)
        return out;
    for (auto it = m_impl->header.begin(); it != m_impl->header.end(); ++it) {
        const std::string value = attribute_value(it.attribute());
        const std::string type = it.attribute().typeName();
        out.emplace_back(it.name(), value.empty() ? type : type + ": " + value);
    }
    return out;
}

ExrHeader ExrHeader::with_string_attribute(const std::string& name, const std::string& value) const
{
    Imf::Header header = m_impl ? m_impl->header : Imf::Header();
    header.erase(name);
    header.insert(name, Imf::StringAttribute(value));
    return detail::make_exr_header(header);
}

ExrHeader ExrHeader::with_chromaticities(const std::array<float, 8>& xy) const
{
    Imf::Header header = m_impl ? m_impl->header : Imf::Header();
    header.erase("chromaticities");
    Imf::addChromaticities(header, Imf::Chromaticities({xy[0], xy[1]}, {xy[2], xy[3]},
                                                       {xy[4], xy[5]}, {xy[6], xy[7]}));
    return detail::make_exr_header(header);
}

ExrHeader ExrHeader::without_attribute(const std::string& name) const
{
    if (!m_impl || m_impl->header.find(name) == m_impl->header.end())
        return *this;
    Imf::Header header = m_impl->header;
    header.erase(name);
    return detail::make_exr_header(header);
}

float ExrHeader::pixel_aspect() const
{
    if (!m_impl)
        return 1.0f;
    // OpenEXR reads the attribute as a float or refuses the file.
    const auto* aspect = m_impl->header.findTypedAttribute<Imf::FloatAttribute>("pixelAspectRatio");
    return aspect ? aspect->value() : 1.0f;
}

ExrHeader ExrHeader::with_pixel_aspect(float aspect) const
{
    Imf::Header header = m_impl ? m_impl->header : Imf::Header();
    header.erase("pixelAspectRatio");
    header.insert("pixelAspectRatio", Imf::FloatAttribute(aspect));
    return detail::make_exr_header(header);
}

namespace detail {

ExrHeader make_exr_header(const Imf::Header& header)
{
    return ExrHeader(std::make_shared<const ExrHeader::Impl>(ExrHeader::Impl{header}));
}

void copy_carried_attributes(const ExrHeader* from, Imf::Header& to)
{
    if (!from || !from->impl())
        return;
    const Imf::Header& src = from->impl()->header;
    for (auto it = src.begin(); it != src.end(); ++it) {
        if (is_storage_attribute(it.name()))
            continue;
        // insert() refuses to change the type of an attribute the target already has (a file
        // may store pixelAspectRatio as a double, say), so replace it outright.
        to.erase(it.name());
        to.insert(it.name(), it.attribute());
    }
}

const char* compression_name(Imf::Compression compression) noexcept
{
    switch (compression) {
    case Imf::NO_COMPRESSION: return "none";
    case Imf::RLE_COMPRESSION: return "rle";
    case Imf::ZIPS_COMPRESSION: return "zips";
    case Imf::ZIP_COMPRESSION: return "zip";
    case Imf::PIZ_COMPRESSION: return "piz";
    case Imf::PXR24_COMPRESSION: return "pxr24";
    case Imf::B44_COMPRESSION: return "b44";
    case Imf::B44A_COMPRESSION: return "b44a";
    case Imf::DWAA_COMPRESSION: return "dwaa";
    case Imf::DWAB_COMPRESSION: return "dwab";
    default: return "unknown";
    }
}

int lines_per_chunk(Imf::Compression compression) noexcept
{
    switch (compression) {
    case Imf::ZIP_COMPRESSION:
    case Imf::PXR24_COMPRESSION: return 16;
    case Imf::PIZ_COMPRESSION:
    case Imf::B44_COMPRESSION:
    case Imf::B44A_COMPRESSION:
    case Imf::DWAA_COMPRESSION: return 32;
    case Imf::DWAB_COMPRESSION: return 256;
    default: return 1;
    }
}

std::string in_quotes(const std::string& path)
{
    return '"' + path + '"';
}

std::string part_label(const std::string& path, int part, const std::string& name)
{
    std::string label = in_quotes(path) + " part " + std::to_string(part);
    return name.empty() ? label : label + " (" + in_quotes(name) + ")";
}

void rethrow_with_context(const std::string& context, ErrorCode code)
{
    try {
        throw;
    } catch (const Error& e) {
        throw Error(e.code(), context + ": " + e.what());
    } catch (const Iex::ErrnoExc& e) {
        throw Error(ErrorCode::Io, context + ": " + one_line(e.what()));
    } catch (const std::bad_alloc&) {
        throw Error(ErrorCode::OutOfMemory, context + ": out of memory");
    } catch (const std::exception& e) {
        throw Error(code, context + ": " + one_line(e.what()));
    } catch (...) {
        throw Error(code, context + ": unknown exception");
    }
}

int set_library_threads(int threads)
{
    const int n = threads > 0 ? threads : std::max(1, int(std::thread::hardware_concurrency()));
    // The pool is the process's, shared by every file open on any thread. OpenEXR 3.1 shrinks it
    // by stopping all its workers, and a task queued meanwhile is never run: the file waiting on
    // it hangs (fpctool did, when one frame read a header with 1 thread while another wrote).
    // So it only grows; the mutex keeps two growing calls from racing on the count.
    static std::mutex resize_mutex;
    const std::lock_guard<std::mutex> lock(resize_mutex);
    if (Imf::globalThreadCount() < n)
        Imf::setGlobalThreadCount(n);
    return n;
}

char* slice_base(const void* first, int x0, int y0, int width, size_t stride)
{
    const int64_t origin = int64_t(x0) + int64_t(y0) * width;
    return const_cast<char*>(static_cast<const char*>(first)) - origin * int64_t(stride);
}

void fill_pointer_tables(const uint64_t* offsets, size_t npix,
                         const std::vector<SampleArray>& arrays, char** tables)
{
    for (size_t c = 0; c < arrays.size(); ++c) {
        char* const first = arrays[c].first;
        const size_t stride = arrays[c].stride;
        char** table = tables + c * npix;
        for (size_t p = 0; p < npix; ++p)
            table[p] = first + (offsets[p] - offsets[0]) * stride;
    }
}

Imf::DeepFrameBuffer deep_frame_buffer(const Box2i& rows, const std::vector<Channel>& channels,
                                       const std::vector<SampleArray>& arrays, uint32_t* counts,
                                       char** tables)
{
    const int width = rows.width();
    const size_t npix = size_t(rows.area());
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT,
                                         slice_base(counts, rows.xmin, rows.ymin, width, 4), 4,
                                         size_t(4) * size_t(width)));
    for (size_t c = 0; c < arrays.size(); ++c)
        fb.insert(channels[c].name,
                  Imf::DeepSlice(
                      arrays[c].type,
                      slice_base(tables + c * npix, rows.xmin, rows.ymin, width, sizeof(char*)),
                      sizeof(char*), sizeof(char*) * size_t(width), int(arrays[c].stride)));
    return fb;
}

} // namespace detail

FPC_NAMESPACE_END
