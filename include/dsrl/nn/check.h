#pragma once
// Argument checks for hot paths. dsrl::require() takes a ready-made std::string, so its message is
// formatted (and heap-allocated) even when the check passes; this macro formats only on failure,
// which keeps per-update calls free of allocation.

#include <fmt/format.h>

#include "dsrl/core/error.h"

#define DSRL_CHECK_ARG(condition, ...)                           \
  do {                                                           \
    if (!(condition)) [[unlikely]]                               \
      throw ::dsrl::InvalidArgument(::fmt::format(__VA_ARGS__)); \
  } while (false)
