// fpc: version, namespace and host/device macros shared by every public header.
#pragma once

#define FPC_VERSION_MAJOR 0
#define FPC_VERSION_MINOR 1
#define FPC_VERSION_PATCH 0
#define FPC_VERSION_STRING "0.1.0"

/// Every public symbol lives in fpc::v0_1 (an inline namespace), so that the OIIO plugin can share
/// a process with another build of fpc, as OpenColorIO and OpenImageIO do.
#define FPC_NAMESPACE_BEGIN                                                                        \
    namespace fpc {                                                                                \
    inline namespace v0_1 {
#define FPC_NAMESPACE_END                                                                          \
    }                                                                                              \
    }

/// Marks shared math that the reference, the oneTBB and the CUDA backends all call.
#if defined(__CUDACC__)
#define FPC_HD __host__ __device__
#else
#define FPC_HD
#endif
