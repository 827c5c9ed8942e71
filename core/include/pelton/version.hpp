#pragma once
// Core API version. The loader compares the whole build fingerprint, so a plugin built
// against any other MAJOR.MINOR is refused (rebuild it). Bump MINOR for additions, MAJOR for any change to an
// existing interface or struct layout.
#define PELTON_API_MAJOR 3
#define PELTON_API_MINOR 0
#define PELTON_PLUGIN_ABI 1
#define PELTON_VERSION_STRING "0.1.0"
