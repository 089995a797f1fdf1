// The binary's version and the commit it was built from (for run folders and reports).
#pragma once

namespace fdpi::suite {

const char* version();  // FDPI_VERSION
const char* commit();   // git describe --always --dirty, or "unknown" outside a checkout

}  // namespace fdpi::suite
