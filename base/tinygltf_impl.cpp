// The one translation unit that compiles Debian's header-only tinygltf.
#define TINYGLTF_IMPLEMENTATION
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "base/tinygltf_config.h"
