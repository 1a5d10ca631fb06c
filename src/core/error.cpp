#include "dsrl/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace dsrl {

void assertion_failed(const char* expression, const char* file, int line) {
  std::fprintf(stderr, "dsrl: internal error: assertion '%s' failed at %s:%d\n", expression, file,
               line);
  std::abort();
}

}  // namespace dsrl
