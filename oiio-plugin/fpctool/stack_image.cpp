#include "stack_image_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/resample.h>
#include <fpc/validate.h>

#include <algorithm>

FPC_NAMESPACE_BEGIN
namespace oiio {

StackImage::StackImage(std::string path, InvalidPolicy invalid)
    : m_path(std::move(path)), m_invalid(invalid)
{
}

const ExrPartInfo& StackImage::part_info() const
{
    if (!m_info)
        m_info = open_reader(1).info();
    return *m_info;
}

DeepExrReader StackImage::open_reader(int threads) const
{
    if (!m_part_name.empty())
        return DeepExrReader(m_path, std::string_view(m_part_name), threads);
    return DeepExrReader(m_path, m_part, threads);
}

StackImage StackImage::derived(std::string label, ExrHeader header, DeepImage image)
{
    StackImage result("");
    result.m_label = std::move(label);
    result.set_header(std::move(header));
    result.set_deep(std::move(image));
    return result;
}

std::string StackImage::label() const
{
    if (!m_label.empty())
        return m_label;
    std::string label = "\"" + m_path + "\"";
    if (m_part_given)
        label +=
            " part " + (m_part_name.empty() ? std::to_string(m_part) : "\"" + m_part_name + "\"");
    return label;
}

std::string StackImage::source() const
{
    return m_info ? part_label(m_path, *m_info) : label();
}

Error StackImage::named(const Error& error) const
{
    const std::string message = error.what();
    const bool names_it = message.rfind(source(), 0) == 0 ||
                          (!m_path.empty() && message.rfind("\"" + m_path + "\"", 0) == 0);
    // A device's failure is not the image's.
    const bool device = error.code() == ErrorCode::NoDevice || error.code() == ErrorCode::Device;
    return names_it || device ? error : Error(error.code(), source() + ": " + message);
}

void StackImage::select_part(const std::string& index_or_name)
{
    if (m_kind != Kind::DeepFile)
        throw Error(ErrorCode::InvalidArgument,
                    "--subimage must follow its input directly; " + label() + " has been read");
    const bool index = !index_or_name.empty() &&
                       std::all_of(index_or_name.begin(), index_or_name.end(),
                                   [](char c) { return c >= '0' && c <= '9'; }) &&
                       index_or_name.size() < 8;
    m_part = index ? std::stoi(index_or_name) : 0;
    m_part_name = index ? std::string() : index_or_name;
    m_part_given = true;
}

DeepImage& StackImage::deep(int threads)
{
    DeepImage& image = deep_samples(threads);
    for (const ColourStep& step : m_waiting_colour)
        apply_colour(image, step, label());
    m_waiting_colour.clear();
    return image;
}

void StackImage::apply_matrices_to_samples(int threads)
{
    auto step = m_waiting_colour.begin();
    if (step == m_waiting_colour.end() || !step->linear())
        return;
    DeepImage& image = deep_samples(threads);
    for (; step != m_waiting_colour.end() && step->linear(); ++step)
        apply_colour(image, *step, label());
    m_waiting_colour.erase(m_waiting_colour.begin(), step);
}

std::vector<Channel> StackImage::deep_channels() const
{
    if (m_kind == Kind::Flat)
        throw Error(ErrorCode::NotDeep, label() + " has been flattened; this needs a deep image");
    return m_kind == Kind::DeepFile ? part_info().channels : m_deep.channels();
}

std::optional<ColourMatrix> StackImage::take_waiting_matrix(FlattenOptions options)
{
    auto step = m_waiting_colour.begin();
    if (step == m_waiting_colour.end() || !step->linear())
        return std::nullopt;
    ColourMatrix total;
    for (; step != m_waiting_colour.end() && step->linear(); ++step)
        total.m = matrix_product(*step->matrix, total.m);
    options.colour_matrix = total;
    if (!colour_matrix_applies(deep_channels(), options))
        return std::nullopt;
    m_waiting_colour.erase(m_waiting_colour.begin(), step);
    return total;
}

DeepImage& StackImage::deep_samples(int threads)
{
    if (m_kind == Kind::Flat)
        throw Error(ErrorCode::NotDeep, label() + " has been flattened; this needs a deep image");
    if (m_kind == Kind::DeepFile) {
        DeepExrReader reader = open_reader(threads);
        if (!m_info)
            m_info = reader.info();
        m_header = m_info->header;
        m_have_header = true;
        DeepImage image = reader.read_all();
        apply_invalid_policy(image, m_invalid, source());
        m_deep = std::move(image);
        m_kind = Kind::Deep;
    }
    return m_deep;
}

const ExrHeader& StackImage::header()
{
    if (!m_have_header) {
        m_header = part_info().header;
        m_have_header = true;
    }
    return m_header;
}

void StackImage::set_deep(DeepImage image)
{
    m_deep = std::move(image);
    m_flat = FlatImage();
    m_kind = Kind::Deep;
}

void StackImage::set_flat(FlatImage image)
{
    m_flat = std::move(image);
    m_deep = DeepImage();
    m_kind = Kind::Flat;
    for (const ColourStep& step : m_waiting_colour)
        apply_colour(m_flat, step, label());
    m_waiting_colour.clear();
}

void StackImage::set_resampled(FlatImage image)
{
    const float aspect =
        resampled_pixel_aspect(header().pixel_aspect(), display_window(), image.display_window());
    set_header(header().with_pixel_aspect(aspect));
    set_flat(std::move(image));
}

Box2i StackImage::display_window() const
{
    switch (m_kind) {
    case Kind::Flat: return m_flat.display_window();
    case Kind::Deep: return m_deep.display_window();
    case Kind::DeepFile: break;
    }
    return part_info().display_window;
}

void StackImage::convert_colour(const ColourStep& step)
{
    if (m_kind == Kind::Flat)
        apply_colour(m_flat, step, label());
    else
        m_waiting_colour.push_back(step);
    m_colorspace = step.to;
    m_colour_converted = true;
}

void StackImage::set_header(ExrHeader header)
{
    m_header = std::move(header);
    m_have_header = true;
}

} // namespace oiio
FPC_NAMESPACE_END
