// Pair kernel compiled for the generic instruction set (flags in engine/CMakeLists.txt).
#include "pair_kernel_body.hpp"

namespace grancyl::detail {
PairKernel pair_kernel_generic(int features) {
  return {pair_kernel_table(features), false};
}
}  // namespace grancyl::detail
