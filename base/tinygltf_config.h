// tinygltf as every translation unit must see it: the same macros everywhere, or the
// class layouts and defaults disagree.  Images are never decoded: the tools use geometry only.
#pragma once

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>
