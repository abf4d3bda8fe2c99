// libFuzzer target for the native FFV1 luma decoder: the input's first bytes are a configuration
// record, the rest one or more packets. Any bytes either decode or are reported (unsupported
// configuration, damaged packet); nothing reads outside them, nothing crashes.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "capture/ffv1.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  // Header: frame width and height (1..64 each; bit 7 of the first byte: the portable
  // Golomb-Rice code, not the BMI/LZCNT one), the configuration record's size.
  const int width = 1 + data[0] % 64, height = 1 + data[1] % 64;
  const bool portable = (data[0] & 0x80) != 0;
  const std::size_t record = std::min<std::size_t>(data[2] + 256 * (data[3] % 4), size - 4);
  data += 4;
  size -= 4;
  // The record and each packet in buffers of their own size, so that a sanitizer sees any
  // read past them.
  const std::vector<std::uint8_t> config(data, data + record);
  std::string why;
  auto decoder =
      labial::capture::Ffv1LumaDecoder::Create(config.data(), config.size(), width, height, &why);
  if (decoder == nullptr) {
    if (why.empty()) std::abort();  // an unsupported configuration says why
    return 0;
  }
  if (portable) decoder->set_bit_instructions(false);
  std::vector<std::uint8_t> luma(static_cast<std::size_t>(width) * height);
  std::size_t at = record;
  // Packets: 2-byte little-endian lengths, then the bytes.
  while (at + 2 <= size) {
    const std::size_t length = std::min<std::size_t>(data[at] + 256 * data[at + 1], size - at - 2);
    at += 2;
    const std::vector<std::uint8_t> packet(data + at, data + at + length);
    at += length;
    std::string error;
    if (!decoder->Decode(packet.data(), packet.size(), luma.data(), width, &error) &&
        error.empty()) {
      std::abort();  // a rejected packet says why
    }
  }
  return 0;
}
