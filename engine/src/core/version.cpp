#include "tilecast/version.hpp"

namespace tilecast {

const char* versionString() { return TILECAST_VERSION_STRING; }

}  // namespace tilecast
