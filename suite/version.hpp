// The binary's version, the commit it was built from, and its numeric platform (for run
// folders, reports and the golden rows of `fdpi regress --golden`).
#pragma once
#include <string>

namespace fdpi::suite {

const char* version();  // FDPI_VERSION
const char* commit();   // git describe --always --dirty, or "unknown" outside a checkout

// What decides the bits of a trial besides the source: the compiler and the instruction-set
// extensions the build was compiled for (-march=native makes them the building machine's),
// e.g. "gcc-12.2.0 x86_64 sse4.2 avx avx2 fma avx512f avx512dq avx512bw avx512vl". Two builds
// with the same source and the same platform give the same numbers for a seed.
std::string numeric_platform();

}  // namespace fdpi::suite
