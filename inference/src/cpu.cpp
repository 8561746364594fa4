// Which kernel paths this CPU and OS can run (CPUID, XGETBV, Linux's AMX permission), and names.
#include <cpuid.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "kernels.hpp"

namespace pivot::inference {

namespace {

struct CpuFeatures {
  bool avx2_fma = false;
  bool avx512 = false;       // F + BW + VL with the OS saving ZMM state
  bool avx512_bf16 = false;  // the above + AVX512-BF16 (vdpbf16ps, vcvtneps2bf16)
  bool amx = false;          // AMX-TILE + AMX-BF16 + AVX512-BF16 (permission checked separately)
};

std::uint64_t xgetbv0() {
  std::uint32_t lo, hi;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
}

CpuFeatures detect() {
  CpuFeatures f;
  unsigned a, b, c, d;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return f;
  const bool fma = (c >> 12) & 1;
  const bool osxsave = (c >> 27) & 1;
  if (!osxsave) return f;
  const std::uint64_t xcr0 = xgetbv0();
  const bool os_avx = (xcr0 & 0x6) == 0x6;
  const bool os_avx512 = (xcr0 & 0xE6) == 0xE6;
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return f;
  const bool avx2 = (b >> 5) & 1;
  const bool avx512f = (b >> 16) & 1, avx512bw = (b >> 30) & 1, avx512vl = (b >> 31) & 1;
  const bool amx_bf16 = (d >> 22) & 1, amx_tile = (d >> 24) & 1;
  unsigned a1 = 0, b1 = 0, c1 = 0, d1 = 0;
  __get_cpuid_count(7, 1, &a1, &b1, &c1, &d1);
  const bool avx512_bf16 = (a1 >> 5) & 1;  // leaf 7 subleaf 1, EAX bit 5
  f.avx2_fma = os_avx && avx2 && fma;
  f.avx512 = f.avx2_fma && os_avx512 && avx512f && avx512bw && avx512vl;
  f.avx512_bf16 = f.avx512 && avx512_bf16;
  f.amx = f.avx512_bf16 && amx_tile && amx_bf16;
  return f;
}

const CpuFeatures& features() {
  static const CpuFeatures f = detect();
  return f;
}

}  // namespace

namespace internal {

bool amx_permission_granted() {
  // Linux keeps the 8 KiB tile-data state off until a process asks for it.
  static const bool granted = [] {
    constexpr long kArchReqXcompPerm = 0x1023;
    constexpr long kXfeatureXtiledata = 18;
    if (syscall(SYS_arch_prctl, kArchReqXcompPerm, kXfeatureXtiledata) != 0) return false;
    return (xgetbv0() >> 17 & 3) == 3;
  }();
  return granted;
}

}  // namespace internal

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kAuto:
      return "auto";
    case Isa::kReference:
      return "ref";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
    case Isa::kAvx512Bf16:
      return "avx512bf16";
    case Isa::kAmx:
      return "amx";
  }
  return "?";
}

logs::Status parse_isa(std::string_view name, Isa* out) {
  for (Isa i :
       {Isa::kAuto, Isa::kReference, Isa::kAvx2, Isa::kAvx512, Isa::kAvx512Bf16, Isa::kAmx}) {
    if (name == isa_name(i)) {
      *out = i;
      return logs::Status::ok();
    }
  }
  return logs::Status::error("unknown inference ISA \"" + std::string(name) +
                             "\" (use auto, ref, avx2, avx512, avx512bf16 or amx)");
}

bool isa_available(Isa isa) {
  switch (isa) {
    case Isa::kAuto:
    case Isa::kReference:
      return true;
    case Isa::kAvx2:
      return features().avx2_fma;
    case Isa::kAvx512:
      return features().avx512;
    case Isa::kAvx512Bf16:
      return features().avx512_bf16;
    case Isa::kAmx:
      return features().amx && internal::amx_permission_granted();
  }
  return false;
}

Isa best_isa() {
  // fp32 paths only: AVX512-BF16 and AMX round inputs to bf16 (probabilities within ~1e-2 of the
  // fp32 paths'), so they are used only when asked for.
  for (Isa i : {Isa::kAvx512, Isa::kAvx2}) {
    if (isa_available(i)) return i;
  }
  return Isa::kReference;
}

}  // namespace pivot::inference
