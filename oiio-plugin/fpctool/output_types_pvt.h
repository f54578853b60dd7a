// -d: the pixel types of outputs, as oiiotool spells them (-d TYPE for every channel, -d CHAN=TYPE
// for one; -o:datatype=TYPE for one output).
#pragma once

#include <fpc/channel.h>
#include <fpc/config.h>

#include <string>
#include <utility>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

struct OutputTypes {
    std::string all; ///< -d TYPE; empty: the format's default
    std::vector<std::pair<std::string, std::string>> channels; ///< -d CHAN=TYPE, in order

    /// The type asked for `channel`, or empty.
    std::string type_of(const std::string& channel) const;
};

/// Adds one -d argument ("half", "Z=float"); throws UsageError for a type oiiotool does not
/// know (uint8, sint8, uint10, uint12, uint16, sint16, uint32, sint32, half, float, double).
void add_output_type(OutputTypes& types, const std::string& argument);

/// The EXR type of `channel` under `types`: UINT channels stay UINT; half and float channels get
/// -d's half or float, else Float. Throws UsageError for a type EXR cannot store there.
PixelType exr_output_type(const OutputTypes& types, const Channel& channel);

/// Checks that every type in `types` can be written to an EXR (`path` names it in messages).
void check_exr_types(const OutputTypes& types, const std::string& path);

} // namespace oiio
FPC_NAMESPACE_END
