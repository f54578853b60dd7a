#include "scene.h"

#include "painter.h"

#include <fpc/error.h>
#include <fpc/exr_writer.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>

namespace fpc_samples {

namespace {

void add_shared_options(OptionParser& parser, const Scene& scene, GeneratorSettings& settings)
{
    parser.add_int("--width", "W", &settings.frame.width, 1, 1 << 16, "image width in pixels");
    parser.add_int("--height", "H", &settings.frame.height, 1, 1 << 16, "image height in pixels");
    parser.add_uint64("--seed", "S", &settings.frame.seed, 0, UINT64_MAX,
                      "random seed: the same options and seed give the same files");
    parser.add_string("-o", "OUT.exr", &settings.output, "the deep EXR to write (required)");
    parser.add_string("--beauty", "FLAT.exr", &settings.beauty,
                      "also write the flat composite of the fragments, made here in painter's "
                      "order (not by fpc's flatten)");
    if (scene.supersampling() > 1)
        parser.add_string("--filtered-beauty", "FLAT.exr", &settings.filtered_beauty,
                          "also write the beauty box-filtered from subpixels to pixels");
    parser.add_flag("--as-rendered", &settings.as_rendered,
                    "store each pixel's samples in the order they were rendered (deepImageState "
                    "messy) instead of front to back (tidy)");
}

double seconds_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Fails before rendering, not after, when an output cannot be written for want of its folder.
void check_output_folder(const std::string& path)
{
    if (path.empty())
        return;
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    std::error_code error;
    if (!folder.empty() && !std::filesystem::is_directory(folder, error))
        throw fpc::Error(fpc::ErrorCode::Io,
                         "cannot write \"" + path + "\": no folder \"" + folder.string() + "\"");
}

void write_float(const std::string& path, const fpc::FlatImage& image)
{
    fpc::FlatWriteOptions options;
    options.force_type = fpc::PixelType::Float;
    fpc::write_flat_exr(path, image, nullptr, options);
}

void generate(const Scene& scene, const GeneratorSettings& settings)
{
    const auto start = std::chrono::steady_clock::now();
    const Fragments fragments(scene.render(settings.frame));
    const double render_s = seconds_since(start);
    const auto write_start = std::chrono::steady_clock::now();
    fpc::write_deep_exr(settings.output,
                        to_deep_image(fragments, settings.as_rendered ? SampleOrder::AsRendered
                                                                      : SampleOrder::FrontToBack));
    if (!settings.beauty.empty() || !settings.filtered_beauty.empty()) {
        const fpc::FlatImage beauty = paint(fragments);
        if (!settings.beauty.empty())
            write_float(settings.beauty, beauty);
        if (!settings.filtered_beauty.empty())
            write_float(settings.filtered_beauty, box_downsample(beauty, scene.supersampling()));
    }
    std::printf("%s: %dx%d, %zu fragments (%s), max depth %u: rendered in %.2f s, written in "
                "%.2f s\n",
                settings.output.c_str(), fragments.width(), fragments.height(), fragments.size(),
                fragments.has_volumes() ? "volume samples" : "point samples", fragments.max_depth(),
                render_s, seconds_since(write_start));
}

} // namespace

bool parse_generator_options(Scene& scene, const std::vector<std::string>& args,
                             GeneratorSettings& settings)
{
    settings.frame = scene.default_frame();
    OptionParser parser(scene.program(), scene.summary());
    add_shared_options(parser, scene, settings);
    scene.add_options(parser);
    if (parser.parse(args))
        return true;
    std::fputs(parser.help().c_str(), stdout);
    return false;
}

int generator_main(Scene& scene, int argc, const char* const* argv)
{
    try {
        GeneratorSettings settings;
        if (!parse_generator_options(scene, std::vector<std::string>(argv + 1, argv + argc),
                                     settings))
            return 0;
        if (settings.output.empty())
            throw fpc::Error(fpc::ErrorCode::InvalidArgument,
                             "no output file (-o OUT.exr; see --help)");
        for (const std::string* path :
             {&settings.output, &settings.beauty, &settings.filtered_beauty})
            check_output_folder(*path);
        generate(scene, settings);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", scene.program(), e.what());
    }
    return 1;
}

} // namespace fpc_samples
