// The skip of every GPU test where no CUDA device is usable.
#pragma once

#include <fpc/exec.h>

#include <gtest/gtest.h>

#define FPC_REQUIRE_CUDA()                                                                         \
    do {                                                                                           \
        if (!fpc::cuda_available())                                                                \
            GTEST_SKIP() << "no CUDA device: skipped";                                             \
    } while (0)
