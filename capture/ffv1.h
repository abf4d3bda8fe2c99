#ifndef LABIAL_CAPTURE_FFV1_H_
#define LABIAL_CAPTURE_FFV1_H_

// A native decoder of the LUMA plane of FFV1 version 3 video (RFC 9043, "FFV1 Video Coding Format
// Versions 0, 1, and 3"), for marker tracking: the grey image is all it needs, and FFV1 decoding
// is the tracking pipeline's bottleneck. It takes less CPU than libavcodec's single thread
// (tracking_bench's "FFV1 grey decode" line) on both codings: chroma is skipped, the
// limited-range stretch fused into the output, and on Golomb-Rice, where each sample's context,
// adaptive state and bit position depend on the one before, the chain from one sample to the next
// is kept short (unmasked context tables, the code's value in one shift, the median by masks, a
// bounds-free bit reader on a padded copy, x86-64's BMI/LZCNT instructions where the processor
// has them).
//
// Scope: version 3 (configuration record in the container's extradata, slices with their
// trailers, slice CRCs), YCbCr colorspace (grey, chroma planes, transparency: all come after the
// luma, which is all this decodes: each slice stops after its first plane), 8 bits per sample,
// Golomb-Rice coding with run mode (coder 0) and range coding with the default or a custom state
// transition table (coders 1, 2), quantisation tables and initial states from the configuration
// record, key frames and non-key frames (contexts carried from the previous frame's slice of the
// same index). Anything else is unsupported (Create() says why) and left to libavcodec.
//
// Damaged data (a slice CRC mismatch, sizes or positions that do not add up, a bitstream that
// runs out) is an error, never concealed; malformed input never reads outside the packet.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace labial::capture {

// The configuration record's fields the decoder uses.
struct Ffv1Config {
  int version = 0;
  int micro_version = 0;
  int coder = 0;  // 0 Golomb-Rice, 1 range coder (default table), 2 range coder (custom table)
  int colorspace = 0;
  int bits_per_sample = 0;
  bool chroma_planes = false;
  int chroma_h_shift = 0;  // log2 of the horizontal chroma subsampling
  int chroma_v_shift = 0;
  bool transparency = false;
  int num_h_slices = 1;
  int num_v_slices = 1;
  int quant_table_count = 0;
  int ec = 0;  // 1: slice CRCs and error status in the slice trailers
  int intra = 0;
};

class Ffv1LumaDecoder {
 public:
  // Parses the configuration record (`extradata`) of a width x height stream. nullptr, with the
  // reason in *why_not, when it is not a configuration this decoder handles or is invalid.
  static std::unique_ptr<Ffv1LumaDecoder> Create(const std::uint8_t* extradata, std::size_t size,
                                                 int width, int height, std::string* why_not);
  ~Ffv1LumaDecoder();
  Ffv1LumaDecoder(const Ffv1LumaDecoder&) = delete;
  Ffv1LumaDecoder& operator=(const Ffv1LumaDecoder&) = delete;

  const Ffv1Config& config() const;
  int width() const;
  int height() const;

  // Decodes one frame (one packet) and writes its luma, width() x height() bytes with rows
  // `stride` bytes apart, to `luma`. False with *error saying what is wrong (slice, line) when
  // the packet is damaged or inconsistent; the next frame must then be a key frame.
  bool Decode(const std::uint8_t* packet, std::size_t size, std::uint8_t* luma,
              std::ptrdiff_t stride, std::string* error);
  // Samples are written through this 256-entry table (e.g. a limited-range luma stretch), copied;
  // nullptr (the default): as decoded.
  void set_output_map(const std::uint8_t* map);
  // Whether Golomb-Rice slices are decoded by code compiled for x86-64's BMI1, BMI2 and LZCNT
  // instructions (a few per cent less time): by default where the processor has them. Both
  // ways decode the same samples; false forces the portable code, true is ignored without them.
  void set_bit_instructions(bool use);
  bool bit_instructions() const;
  // Whether the last frame Decode() accepted was a key frame.
  bool key_frame() const;
  // Forgets the contexts (after a seek): the next frame must be a key frame.
  void Reset();

 private:
  Ffv1LumaDecoder();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace labial::capture

#endif  // LABIAL_CAPTURE_FFV1_H_
