#include <cstdlib>
#include <string_view>

#include "candidate_scan.hpp"
#include "pair_kernel.hpp"

namespace grancyl::detail {

namespace {
std::string_view chosen_isa() {
  const char* env = std::getenv("GRANCYL_ISA");
  const std::string_view want = env ? env : "";
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                      __builtin_cpu_supports("avx512vl");
  const bool avx2 = __builtin_cpu_supports("avx2");
  if (want == "generic") return "generic";
  if (want == "avx2" && avx2) return "avx2";
  if ((want.empty() || want == "avx512") && avx512) return "avx512";
  if (avx2) return "avx2";
  return "generic";
}
}  // namespace

const char* selected_pair_kernel_isa() {
  return chosen_isa().data();
}

PairKernel select_pair_kernel(int features) {
  const std::string_view isa = chosen_isa();
  if (isa == "avx512") return pair_kernel_avx512(features);
  if (isa == "avx2") return pair_kernel_avx2(features);
  return pair_kernel_generic(features);
}

OwnerScanFn select_owner_scan(bool periodic) {
  return chosen_isa() == "avx512" ? owner_scan_avx512(periodic) : nullptr;
}

}  // namespace grancyl::detail
