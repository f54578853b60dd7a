#include "random_suites.h"

#include <fpc/channel_policy.h>

#include <ostream>

namespace fpc_test {
namespace {

RandomDeepOptions base(uint64_t seed)
{
    RandomDeepOptions o;
    o.seed = seed;
    return o;
}

} // namespace

std::vector<RandomSuite> random_suites()
{
    std::vector<RandomSuite> s;
    {
        RandomDeepOptions o = base(101);
        o.volume_fraction = 0;
        o.coincident_fraction = 0;
        o.unsorted_fraction = 0;
        o.zback = false;
        s.push_back({"SortedPoints", o});
    }
    {
        RandomDeepOptions o = base(102);
        o.volume_fraction = 0;
        o.coincident_fraction = 0;
        o.unsorted_fraction = 1;
        s.push_back({"UnsortedPoints", o});
    }
    {
        RandomDeepOptions o = base(103);
        o.volume_fraction = 0.6;
        o.coincident_fraction = 0.2;
        o.mean_samples = 8;
        s.push_back({"OverlappingAndCoincidentVolumes", o});
    }
    {
        RandomDeepOptions o = base(104);
        o.volume_fraction = 0.3;
        o.coincident_fraction = 0.0;
        o.mean_samples = 12;
        o.max_samples = 128;
        s.push_back({"PointsInsideVolumes", o});
    }
    {
        RandomDeepOptions o = base(105);
        o.volume_fraction = 0.5;
        o.opaque_fraction = 0.3;
        s.push_back({"OpaqueVolumes", o});
    }
    {
        RandomDeepOptions o = base(106);
        o.opaque_fraction = 0.25;
        o.zero_alpha_fraction = 0.25;
        s.push_back({"AlphaExactlyZeroAndOne", o});
    }
    {
        RandomDeepOptions o = base(107);
        o.alphas = Alphas::PerChannel;
        s.push_back({"PerChannelAlpha", o});
    }
    {
        RandomDeepOptions o = base(108);
        o.alphas = Alphas::RenderMan;
        s.push_back({"RenderManAlpha", o});
    }
    {
        RandomDeepOptions o = base(109);
        o.alphas = Alphas::Layered;
        s.push_back({"LayeredChannels", o});
    }
    {
        RandomDeepOptions o = base(110);
        o.ids = true;
        s.push_back({"UintIds", o});
    }
    {
        RandomDeepOptions o = base(111);
        o.empty_fraction = 0.7;
        o.xmin = -17;
        o.ymin = 5;
        s.push_back({"EmptyPixelsAndOffsetWindow", o});
    }
    {
        RandomDeepOptions o = base(112);
        o.width = 32;
        o.height = 16;
        o.big_pixel_samples = 10000;
        o.volume_fraction = 0.2;
        s.push_back({"PixelWith10000Samples", o});
    }
    {
        RandomDeepOptions o = base(113);
        o.width = 96;
        o.height = 64;
        o.mean_samples = 30;
        o.max_samples = 3000;
        o.volume_fraction = 0.0;
        o.coincident_fraction = 0.0;
        o.unsorted_fraction = 0.3;
        o.zback = false;
        s.push_back({"DeepPointsLongTail", o});
    }
    {
        RandomDeepOptions o = base(114);
        o.mean_samples = 40;
        o.max_samples = 400;
        o.opaque_fraction = 0.0;
        o.zero_alpha_fraction = 0.1;
        o.ids = true;
        o.alpha_scale = 1e-4f;
        s.push_back({"TinyAlphas", o});
    }
    return s;
}

void PrintTo(const RandomSuite& suite, std::ostream* os)
{
    *os << suite.name;
}

std::vector<OptionCase> flatten_option_cases()
{
    std::vector<OptionCase> cases;
    fpc::FlattenOptions o;
    o.z_mode = fpc::ZMode::Opaque;
    cases.push_back({"Opaque", o});
    o.z_mode = fpc::ZMode::Filtered;
    cases.push_back({"Filtered", o});
    o.z_mode = fpc::ZMode::Range;
    cases.push_back({"Range", o});
    o = {};
    o.inverse_depth = true;
    o.empty_depth = 1e6f;
    cases.push_back({"InverseDepthAndFill", o});
    o = {};
    o.channel_rules = fpc::parse_policy_rules("R=front,G=min,B=max,*A*=max,id=max,Z=min,ZBack=max");
    cases.push_back({"Policies", o});
    return cases;
}

void PrintTo(const OptionCase& option_case, std::ostream* os)
{
    *os << option_case.name;
}

} // namespace fpc_test
