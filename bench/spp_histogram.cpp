/// fpc_spp_histogram: samples-per-pixel histogram of a deep EXR, the data of the paper's
/// Figure 2 (how many (sub)pixels have each depth complexity).
///
///   fpc_spp_histogram IN.exr
///
/// Prints one line per sample count present in the file, "samples<TAB>pixels", in increasing
/// order, empty pixels (0) included, after a "# file: samples, max" comment line. Reads only the
/// sample counts (fpc::DeepExrReader::read_sample_counts), band by band.
#include <fpc/exr_reader.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <map>
#include <string_view>
#include <vector>

int main(int argc, char** argv)
{
    if (argc != 2 || argv[1][0] == '-') {
        std::fprintf(stderr, "usage: fpc_spp_histogram IN.exr\n");
        return argc == 2 && std::string_view(argv[1]) == "--help" ? 0 : 1;
    }
    try {
        fpc::DeepExrReader reader(argv[1]);
        const fpc::Box2i& window = reader.info().data_window;
        std::map<uint32_t, uint64_t> histogram;
        uint64_t total = 0;
        constexpr int kBandRows = 64;
        std::vector<uint32_t> counts;
        for (int y0 = window.ymin; y0 <= window.ymax; y0 += kBandRows) {
            const int y1 = std::min(window.ymax, y0 + kBandRows - 1);
            counts.resize(size_t(window.width()) * size_t(y1 - y0 + 1));
            reader.read_sample_counts(y0, y1, counts.data());
            for (uint32_t n : counts) {
                ++histogram[n];
                total += n;
            }
        }
        std::printf("# %s: %llu samples, max %u per pixel\n", argv[1],
                    static_cast<unsigned long long>(total),
                    histogram.empty() ? 0u : histogram.rbegin()->first);
        for (const auto& [samples, pixels] : histogram)
            std::printf("%u\t%llu\n", samples, static_cast<unsigned long long>(pixels));
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fpc_spp_histogram: %s\n", e.what());
    }
    return 1;
}
