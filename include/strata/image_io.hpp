// strata — image files: writing and reading Images (strata/types.hpp) through OpenImageIO.
#pragma once

#include <string>

#include "strata/types.hpp"

namespace strata {

// Writes an image through OpenImageIO: .exr as float linear premultiplied RGBA; .png (and other
// 8-bit formats) as sRGB-encoded straight alpha. Throws strata::Error naming the file.
void write_image(const Image& image, const std::string& path);

// Throws strata::Error naming the file when OpenImageIO cannot write its format (by extension).
void check_image_format(const std::string& path);

// Reads an image through OpenImageIO into linear premultiplied RGBA (sRGB decoded for 8-bit).
Image read_image(const std::string& path);

}  // namespace strata
