// fpc::Channel: a deep or flat channel's name, stored type, role and associated alpha.
#pragma once

#include <fpc/config.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN

/// How a channel is stored in a file. The values equal OpenEXR's Imf::PixelType.
enum class PixelType : uint8_t { Uint = 0, Half = 1, Float = 2 };

/// How an operation treats a channel (SPEC.md section 1).
enum class ChannelRole : uint8_t {
    Color, ///< premultiplied colour or auxiliary data, composited with its associated alpha
    Alpha, ///< an alpha channel (A, AR/AG/AB, RA/GA/BA, in any layer); its own alpha group
    Z,     ///< the base-layer "Z": front depth of each sample
    ZBack, ///< the base-layer "ZBack": back depth (absent means ZBack = Z)
    Id,    ///< an integer (UINT) identifier: never blended
};

/// One channel of an image.
struct Channel {
    std::string name;                  ///< full name, layers included ("diffuse.R")
    PixelType type = PixelType::Float; ///< stored type; in memory half and float are float
    ChannelRole role = ChannelRole::Color;
    int alpha = -1; ///< index of the associated alpha channel: itself for an Alpha channel; -1
                    ///< for Z, ZBack, Id, and for a Color channel when the image has no alpha

    friend bool operator==(const Channel& a, const Channel& b)
    {
        return a.name == b.name && a.type == b.type && a.role == b.role && a.alpha == b.alpha;
    }
};

/// Printable names ("half", "alpha").
const char* to_string(PixelType type) noexcept;
const char* to_string(ChannelRole role) noexcept;

/// Builds the channel table for channels of the given names and types, in the given order,
/// assigning roles and associated alphas by SPEC.md section 1:
/// - "Z" and "ZBack" without a layer prefix are depth; a "Z" inside a layer is auxiliary data.
/// - UINT channels are identifiers.
/// - A, AR, AG, AB, RA, GA, BA (in any layer) are alpha channels. RA/GA/BA (RenderMan style)
///   mean what AR/AG/AB mean; where both spellings exist, AR/AG/AB win.
/// - R, G, B take AR/AG/AB, else RA/GA/BA, else A; every other channel takes A. The lookup starts
///   in the channel's own layer and walks outwards to the base layer:
///   L1.L2.G -> L1.L2.AG -> L1.L2.GA -> L1.L2.A -> L1.AG -> L1.GA -> L1.A -> AG -> GA -> A.
struct ChannelSpec {
    std::string name;
    PixelType type = PixelType::Float;
};
std::vector<Channel> make_channel_table(const std::vector<ChannelSpec>& specs);

/// The alpha channel of `channels` that stands in for an alpha named `alpha_name` that they
/// lack, found as a colour of that alpha's group would find its own: a missing L.AR (or L.RA)
/// takes L.RA (L.AR), then L.A, then AR/RA/A of the enclosing layers out to the base layer; a
/// missing L.A takes the A of the enclosing layers. The channel itself when present; -1 if none.
int find_alpha_stand_in(const std::vector<Channel>& channels, const std::string& alpha_name);

/// Index of the channel with exactly this name, or -1.
int find_channel(const std::vector<Channel>& channels, std::string_view name) noexcept;

FPC_NAMESPACE_END
