#include "suite/version.hpp"

#include "fdpi_commit.hpp"

namespace fdpi::suite {

const char* version() { return FDPI_VERSION; }
const char* commit() { return FDPI_COMMIT; }

}  // namespace fdpi::suite
