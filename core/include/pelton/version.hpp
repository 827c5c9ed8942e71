#pragma once
// Core API version. Plugins compiled against a different major, or a newer minor,
// are refused by the loader. Bump MINOR for additions, MAJOR for any change to an
// existing interface or struct layout.
#define PELTON_API_MAJOR 2
#define PELTON_API_MINOR 0
#define PELTON_PLUGIN_ABI 1
#define PELTON_VERSION_STRING "0.1.0"
