// Device memory of the CUDA backend: buffers that grow and are reused across bands, and the
// layout builder that workspace sizing and carving share (STYLE practice 6).
#pragma once

#include "cuda/cuda_check_pvt.cuh"

#include <cstddef>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// Places sub-buffers one after another, 256-byte aligned. The same routine runs once to size
/// a workspace (base = nullptr) and once to carve it.
class Layout {
public:
    explicit Layout(void* base = nullptr) : m_base(static_cast<char*>(base)) {}
    template <class T> T* take(size_t count)
    {
        const size_t at = (m_size + 255) / 256 * 256;
        m_size = at + count * sizeof(T);
        return m_base ? reinterpret_cast<T*>(m_base + at) : nullptr;
    }
    /// Reserves raw bytes (CUB temporary storage).
    void* take_bytes(size_t bytes) { return take<unsigned char>(bytes); }
    size_t size() const { return m_size; }

private:
    char* m_base;
    size_t m_size = 0;
};

/// A device allocation that grows on demand and never shrinks (kept across bands).
class DeviceBuffer {
public:
    DeviceBuffer() = default;
    ~DeviceBuffer();
    DeviceBuffer(const DeviceBuffer&) = delete;
    DeviceBuffer& operator=(const DeviceBuffer&) = delete;

    /// At least `bytes` of device memory. Synchronises `stream` before it reallocates, so the
    /// old contents must not be needed.
    void* reserve(size_t bytes, cudaStream_t stream);
    size_t capacity() const { return m_size; }

private:
    void* m_ptr = nullptr;
    size_t m_size = 0;
};

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
