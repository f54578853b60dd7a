// fpc::ExrHeader: the attributes of one part of an EXR file, kept so that writers can carry them.
#pragma once

#include <fpc/config.h>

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

    struct Impl;
    explicit ExrHeader(std::shared_ptr<const Impl> impl);
    const Impl* impl() const { return m_impl.get(); }

private:
    std::shared_ptr<const Impl> m_impl;
};

FPC_NAMESPACE_END
