// fpc::ExrHeader: the attributes of one part of an EXR file, kept so that writers can carry them.
#pragma once

#include <fpc/config.h>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

FPC_NAMESPACE_BEGIN

/// An opaque copy of an OpenEXR part header (every attribute, typed). Copyable; cheap to copy
/// (shared, immutable). Writers take one to keep the input's metadata: chromaticities, pixel
/// aspect, owner, comments, capture date, view, multiView and so on.
class ExrHeader {
public:
    ExrHeader();
    ~ExrHeader();
    ExrHeader(const ExrHeader&);
    ExrHeader& operator=(const ExrHeader&);

    /// Each attribute as (name, "type: value") for printing, in the header's order.
    std::vector<std::pair<std::string, std::string>> describe() const;

    /// A copy with the string attribute `name` set to `value` (replacing any attribute of that
    /// name), e.g. "oiio:ColorSpace" after a colour conversion.
    ExrHeader with_string_attribute(const std::string& name, const std::string& value) const;
    /// A copy whose chromaticities attribute holds `xy`: the CIE x, y of the red, green and
    /// blue primaries and of the white point, in that order (replacing any it had).
    ExrHeader with_chromaticities(const std::array<float, 8>& xy) const;
    /// A copy without the attribute `name` (unchanged when it has none), e.g. chromaticities
    /// that a conversion made wrong.
    ExrHeader without_attribute(const std::string& name) const;
    /// The width / height of a pixel: the pixelAspectRatio attribute, 1 when there is none.
    float pixel_aspect() const;
    /// A copy whose pixelAspectRatio is the float `aspect` (replacing any it had), e.g. after a
    /// resample to another pixel grid (resampled_pixel_aspect in resample.h).
    ExrHeader with_pixel_aspect(float aspect) const;

    struct Impl;
    explicit ExrHeader(std::shared_ptr<const Impl> impl);
    const Impl* impl() const { return m_impl.get(); }

private:
    std::shared_ptr<const Impl> m_impl;
};

FPC_NAMESPACE_END
