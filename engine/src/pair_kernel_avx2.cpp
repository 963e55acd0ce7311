// Pair kernel compiled for the avx2 instruction set (flags in engine/CMakeLists.txt).
#include "pair_kernel_body.hpp"

namespace grancyl::detail {
PairKernel pair_kernel_avx2(int features) {
  return {pair_kernel_table(features), false};
}
}  // namespace grancyl::detail
