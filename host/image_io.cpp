// strata — image files through OpenImageIO.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "strata/error.hpp"
#include "strata/image_io.hpp"

namespace strata {

namespace {

float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

bool is_float_format(const std::string& ext) { return ext == ".exr" || ext == ".hdr" || ext == ".tif" || ext == ".tiff"; }

std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

}  // namespace

void check_image_format(const std::string& path) {
  if (!OIIO::ImageOutput::create(path))
    throw Error(path + ": cannot write this image format (" + OIIO::geterror() + ")");
}

void write_image(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 || image.rgba.size() != size_t(image.width) * image.height * 4)
    throw Error(path + ": cannot write an empty or inconsistent image");
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw Error(path + ": cannot write this image format (" + OIIO::geterror() + ")");
  const std::string ext = extension(path);
  if (is_float_format(ext)) {
    OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
    spec.attribute("oiio:ColorSpace", "Linear");
    if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, image.rgba.data()) || !out->close())
      throw Error(path + ": " + out->geterror());
    return;
  }
  // 8-bit: straight alpha, sRGB-encoded colour.
  std::vector<uint8_t> px(image.rgba.size());
  for (size_t i = 0; i < image.rgba.size(); i += 4) {
    float a = std::clamp(image.rgba[i + 3], 0.0f, 1.0f);
    for (int c = 0; c < 3; ++c) {
      float straight = a > 0 ? image.rgba[i + c] / a : 0.0f;
      px[i + c] = uint8_t(std::lround(linear_to_srgb(straight) * 255.0f));
    }
    px[i + 3] = uint8_t(std::lround(a * 255.0f));
  }
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  spec.attribute("oiio:UnassociatedAlpha", 1);
  if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, px.data()) || !out->close())
    throw Error(path + ": " + out->geterror());
}

Image read_image(const std::string& path) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // 8-bit files: straight alpha; strata decodes, then premultiplies
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw Error(path + ": cannot read image (" + OIIO::geterror() + ")");
  const OIIO::ImageSpec& spec = in->spec();
  // The header's claims are checked before anything is allocated for them: each side at most
  // 32768, at most 2^27 pixels (a 16384 x 8192 panorama), 1..64 channels.
  constexpr int kMaxSide = 32768;
  constexpr uint64_t kMaxPixels = uint64_t(1) << 27;
  if (spec.width <= 0 || spec.height <= 0 || spec.width > kMaxSide || spec.height > kMaxSide ||
      uint64_t(spec.width) * uint64_t(spec.height) > kMaxPixels || spec.nchannels < 1 || spec.nchannels > 64)
    throw Error(path + ": image of " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " with " +
                std::to_string(spec.nchannels) + " channels is beyond strata's limits (sides up to " +
                std::to_string(kMaxSide) + ", " + std::to_string(kMaxPixels) + " pixels, 64 channels)");
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  int nc = spec.nchannels;
  std::vector<float> px(size_t(spec.width) * spec.height * nc);
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, px.data())) throw Error(path + ": " + in->geterror());
  bool srgb = !is_float_format(extension(path));
  bool straight = spec.get_int_attribute("oiio:UnassociatedAlpha", 0) != 0 || srgb;
  img.rgba.resize(size_t(spec.width) * spec.height * 4);
  for (size_t p = 0; p < size_t(spec.width) * spec.height; ++p) {
    float c[4] = {0, 0, 0, 1};
    for (int k = 0; k < std::min(nc, 4); ++k) c[k] = px[p * nc + k];
    if (nc == 1) c[1] = c[2] = c[0];
    if (nc == 2) { c[3] = c[1]; c[1] = c[2] = c[0]; }
    for (int k = 0; k < 3; ++k) {
      float v = srgb ? srgb_to_linear(c[k]) : c[k];
      img.rgba[p * 4 + k] = straight ? v * c[3] : v;
    }
    img.rgba[p * 4 + 3] = c[3];
  }
  return img;
}

}  // namespace strata
