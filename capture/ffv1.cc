#include "capture/ffv1.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <cpuid.h>
#define LABIAL_FFV1_BIT_INSTRUCTIONS 1
#endif

// Section numbers below are RFC 9043's.
namespace labial::capture {
namespace {

constexpr int kContextSize = 32;      // range coder states per context (4.1.1.5)
constexpr int kWideTable = 512;       // QuantSet::wide's stride
constexpr int kMaxQuantTables = 8;    // quant_table_set_count's limit
constexpr int kMaxContexts = 32768;   // contexts of one quantisation table set
constexpr int kMaxOverreadBytes = 2;  // range coder bytes past the slice it may ask for

// 3.8.1.4: the default state transition table (one_state).
constexpr std::array<std::uint8_t, 256> kDefaultStateTransition = {
    0,   0,   0,   0,   0,   0,   0,   0,   20,  21,  22,  23,  24,  25,  26,  27,  28,  29,  30,
    31,  32,  33,  34,  35,  36,  37,  37,  38,  39,  40,  41,  42,  43,  44,  45,  46,  47,  48,
    49,  50,  51,  52,  53,  54,  55,  56,  56,  57,  58,  59,  60,  61,  62,  63,  64,  65,  66,
    67,  68,  69,  70,  71,  72,  73,  74,  75,  75,  76,  77,  78,  79,  80,  81,  82,  83,  84,
    85,  86,  87,  88,  89,  90,  91,  92,  93,  94,  94,  95,  96,  97,  98,  99,  100, 101, 102,
    103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 114, 115, 116, 117, 118, 119, 120,
    121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 133, 134, 135, 136, 137, 138,
    139, 140, 141, 142, 143, 144, 145, 146, 147, 148, 149, 150, 151, 152, 152, 153, 154, 155, 156,
    157, 158, 159, 160, 161, 162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 171, 172, 173, 174,
    175, 176, 177, 178, 179, 180, 181, 182, 183, 184, 185, 186, 187, 188, 189, 190, 190, 191, 192,
    194, 194, 195, 196, 197, 198, 199, 200, 201, 202, 202, 204, 205, 206, 207, 208, 209, 209, 210,
    211, 212, 213, 215, 215, 216, 217, 218, 219, 220, 220, 222, 223, 224, 225, 226, 227, 227, 229,
    229, 230, 231, 232, 234, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244, 245, 246, 247,
    248, 248, 0,   0,   0,   0,   0,   0,   0};

// Run mode (3.8.2.2): bits of the run length part for each run_index.
constexpr std::array<std::uint8_t, 41> kLog2Run = {
    0, 0, 0, 0, 1, 1,  1,  1,  2,  2,  2,  2,  3,  3,  3,  3,  4,  4,  5,  5, 6,
    6, 7, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24};

// Next state after a decision, by decoded bit: next[bit][state].
struct StateTable {
  std::array<std::array<std::uint8_t, 256>, 2> next{};
};

// one_state as given; zero_state[i] = 256 - one_state[256 - i] (3.8.1.3). The default table
// leaves zero_state[0] and [255] at 0, a custom one sets [255] from one_state[1].
StateTable MakeStateTable(const std::array<std::uint8_t, 256>& one, bool custom) {
  StateTable t;
  t.next[1] = one;
  const int last = custom ? 255 : 254;
  for (int i = 1; i <= last; ++i) {
    t.next[0][static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(256 - one[static_cast<std::size_t>(256 - i)]);
  }
  return t;
}

// CRC-32, IEEE polynomial 0x04C11DB7, most significant bit first, initial value 0, no final
// inversion: a block ending with its own CRC (big-endian) has remainder 0 (4.9.3, 4.6). Four
// bytes a step ("slicing by 4"): t[k][b] is the CRC of byte b followed by k zero bytes.
struct CrcTable {
  std::array<std::array<std::uint32_t, 256>, 4> t{};
  CrcTable() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i << 24;
      for (int b = 0; b < 8; ++b) c = (c & 0x80000000u) != 0 ? (c << 1) ^ 0x04C11DB7u : c << 1;
      t[0][i] = c;
    }
    for (std::size_t k = 1; k < 4; ++k) {
      for (std::size_t i = 0; i < 256; ++i) {
        const std::uint32_t c = t[k - 1][i];
        t[k][i] = (c << 8) ^ t[0][c >> 24];
      }
    }
  }
};

std::uint32_t Crc32(const std::uint8_t* data, std::size_t size) {
  static const CrcTable table;
  const auto& t = table.t;
  std::uint32_t crc = 0;
  std::size_t i = 0;
  for (; i + 4 <= size; i += 4) {
    const std::uint32_t v = crc ^ ((static_cast<std::uint32_t>(data[i]) << 24) |
                                   (static_cast<std::uint32_t>(data[i + 1]) << 16) |
                                   (static_cast<std::uint32_t>(data[i + 2]) << 8) | data[i + 3]);
    crc = t[3][v >> 24] ^ t[2][(v >> 16) & 0xFF] ^ t[1][(v >> 8) & 0xFF] ^ t[0][v & 0xFF];
  }
  for (; i < size; ++i) crc = (crc << 8) ^ t[0][(crc >> 24) ^ data[i]];
  return crc;
}

std::uint32_t ReadBe24(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 16) | (static_cast<std::uint32_t>(p[1]) << 8) | p[2];
}

// 3.8.1: the range decoder. Bytes past `end` read as 0 and are counted (overread).
class RangeDecoder {
 public:
  // False when fewer than 2 bytes or an impossible first value.
  bool Init(const std::uint8_t* begin, const std::uint8_t* end, const StateTable* table) {
    pos_ = begin;
    end_ = end;
    table_ = table;
    overread_ = 0;
    if (end - begin < 2) return false;
    low_ = (static_cast<std::uint32_t>(begin[0]) << 8) | begin[1];
    pos_ += 2;
    range_ = 0xFF00;
    return low_ < range_;
  }
  void set_table(const StateTable* table) { table_ = table; }

  inline int Bit(std::uint8_t* state) {
    const std::uint32_t s = *state;
    const std::uint32_t split = (range_ * s) >> 8;
    const std::uint32_t zero_range = range_ - split;
    const int bit = low_ >= zero_range;
    low_ -= bit ? zero_range : 0;
    range_ = bit ? split : zero_range;
    *state = table_->next[static_cast<std::size_t>(bit)][s];
    if (range_ < 0x100) {
      range_ <<= 8;
      low_ <<= 8;
      if (pos_ < end_) {
        low_ |= *pos_++;
      } else {
        ++overread_;
      }
    }
    return bit;
  }

  // 3.8.1.2: a scalar, its exponent, mantissa and sign each with their own states.
  inline int Symbol(std::uint8_t* state, bool is_signed) {
    if (Bit(state)) return 0;
    // Exponents 0 and 1 (the values 1 to 3, the commonest after 0) without the loops, whose
    // exits the data decides: a few per cent less time on range-coded video.
    if (!Bit(state + 1)) return is_signed && Bit(state + 11) ? -1 : 1;
    if (!Bit(state + 2)) {
      const int v = 2 + Bit(state + 22);
      return is_signed && Bit(state + 12) ? -v : v;
    }
    int e = 2;
    while (Bit(state + 1 + std::min(e, 9))) {
      if (++e > 31) {
        overread_ = kMaxOverreadBytes + 1;  // not a valid symbol: reported as an overrun
        return 0;
      }
    }
    std::uint32_t a = 1;
    for (int i = e - 1; i >= 0; --i)
      a = 2 * a + static_cast<std::uint32_t>(Bit(state + 22 + std::min(i, 9)));
    const bool negative = is_signed && Bit(state + 11 + std::min(e, 10));
    const int v = static_cast<int>(a & 0x7FFFFFFFu);
    return negative ? -v : v;
  }

  bool overrun() const { return overread_ > kMaxOverreadBytes; }
  const std::uint8_t* position() const { return pos_; }

 private:
  std::uint32_t low_ = 0, range_ = 0;
  const std::uint8_t* pos_ = nullptr;
  const std::uint8_t* end_ = nullptr;
  const StateTable* table_ = nullptr;
  int overread_ = 0;
};

// MSB-first bit reader for the Golomb-Rice part of a slice: the bit position alone, each peek an
// unaligned 8-byte load there (two registers where a refilled window takes three). It reads a
// copy of the slice's bits followed by zeros (RicePadding), enough of them for the bits one line
// can take at most, with no bounds check; past the end it reads those zeros, and the caller
// checks once per line that no more bits were used than the slice has.
class BitReader {
 public:
  // [begin, begin + size) followed by at least RicePadding's zeros.
  void Init(const std::uint8_t* begin, std::size_t size) {
    begin_ = begin;
    position_ = 0;
    size_bits_ = 8 * size;
  }
  // The bits from the position on; at least 57 of them are the stream's.
  inline std::uint64_t Peek() const {
    std::uint64_t v;
    std::memcpy(&v, begin_ + (position_ >> 3), 8);
    return __builtin_bswap64(v) << (position_ & 7);
  }
  inline void Skip(int n) { position_ += static_cast<unsigned>(n); }
  bool overrun() const { return position_ > size_bits_; }

 private:
  const std::uint8_t* begin_ = nullptr;
  std::size_t position_ = 0, size_bits_ = 0;
};

// The top n bits of `window` (n in 0..32).
inline std::uint32_t TopBits(std::uint64_t window, int n) {
  return static_cast<std::uint32_t>((window >> 1) >> (63 - n));
}

// The zeros after a slice's bits in the copy BitReader reads, for lines of w samples: a line
// begins at most 8 bytes past the end (else the line before was an overrun), and takes at most
// w sample codes of at most 11 + 1 + 16 bits (k <= 16 as error_sum < 2^16) and w + 1 run codes
// of at most 1 + 24 bits, under 7 bytes a sample; a refill reads 8 bytes.
std::size_t RicePadding(int w) { return 8 * static_cast<std::size_t>(w) + 64; }

// 3.8.2.4: a Golomb-Rice context's adaptive state, with its parameter k kept up to date by the
// adaptation (k depends on count and error_sum only), off the next symbol's critical path.
struct VlcState {
  std::int16_t drift = 0;
  std::uint16_t error_sum = 4;
  std::int16_t bias = 0;
  // (32 - k) | count << 8 (count 1..128), k the smallest with count << k >= error_sum: its low
  // 6 bits are the shift ReadRiceCode takes, and the mask costs nothing (x86's 64-bit shifts
  // count modulo 64). No 8-bit fields: stores through char types may alias anything, and the
  // decoder's state would be reloaded from memory after each.
  std::uint16_t shift_count = (32 - 2) | 1 << 8;
  int count() const { return shift_count >> 8; }
};

inline int FloorLog2(std::uint32_t v) { return 31 - __builtin_clz(v | 1); }

// 3.8.2: the Golomb-Rice code of one sample difference by state s's k: its value folded to
// unsigned (the sign in the lowest bit), an escape taken as the value it codes. The unary
// prefix (zeros) and the bits after it come from the reader before k is known: the code's value
// zeros << k | (the next k bits) is then one shift by 32 - k of zeros << 32 | the next 32 bits.
inline std::uint32_t ReadRiceCode(BitReader& br, const VlcState& s) {
  const std::uint64_t w = br.Peek();
  const int zeros = w == 0 ? 64 : __builtin_clzll(w);
  if (zeros < 12) [[likely]] {  // at most 12 + 16 bits
    const std::uint64_t both = (static_cast<std::uint64_t>(zeros) << 32) | (w << (zeros + 1)) >> 32;
    br.Skip(zeros + 33 - (s.shift_count & 0xFF));
    return static_cast<std::uint32_t>(both >> (s.shift_count & 63));
  }
  br.Skip(12 + 8);  // escape: 12 zeros, then the value minus 11 in 8 bits
  return TopBits(w << 12, 8) + 11;
}

// 3.8.2.4: the state adapted to the difference v (before the bias is added).
inline void Adapt(VlcState& s, int v) {
  int drift = s.drift + v;
  int c = s.count();
  std::uint32_t es = static_cast<std::uint16_t>(s.error_sum + std::abs(v));
  if (c == 128) {
    c >>= 1;
    drift >>= 1;
    es >>= 1;
  }
  ++c;
  // Selects, which GCC makes branches: faster here than masks (measured), which lengthen the
  // chain through the state when a context repeats.
  const bool down = drift <= -c, up = drift > 0;
  const int bias = s.bias + (up ? 1 : 0) - (down ? 1 : 0);
  s.bias = static_cast<std::int16_t>(std::clamp(bias, -128, 127));
  const int down_drift = std::max(drift + c, 1 - c), up_drift = std::min(drift - c, 0);
  drift = down ? down_drift : up ? up_drift : drift;
  s.drift = static_cast<std::int16_t>(drift);
  s.error_sum = static_cast<std::uint16_t>(es);
  int nk = std::max(0, FloorLog2(es) - FloorLog2(static_cast<std::uint32_t>(c)));
  nk += (static_cast<std::uint32_t>(c) << nk) < es;
  s.shift_count = static_cast<std::uint16_t>((32 - nk) | c << 8);
}

// 3.8.2: the sample whose difference from the prediction `predicted` is coded next, in a
// context of sign `sign` (0 or -1) and state `s`, the state adapted (8 bits, 0..255).
// The difference d = int8(v + bias), v the code's value with the sign the drift gives it, is
// added as +d or -d; modulo 256 the -d is ~v + 1 - bias, so the value's sign flip, the state's
// and the context's fold into one exclusive or, and the bias into the prediction: the chain from
// the code to the sample is a few operations.
inline int ReadRiceSample(BitReader& br, VlcState& s, int sign, int predicted) {
  const int drift_sign = (2 * s.drift + s.count()) >> 31;
  const int base = predicted + ((s.bias ^ sign) - sign) - sign;
  const std::uint32_t u = ReadRiceCode(br, s);
  const int magnitude = static_cast<int>(u >> 1);
  const int odd = static_cast<int>(u & 1);
  const int sample = (base + (magnitude ^ (-odd ^ drift_sign ^ sign))) & 0xFF;
  Adapt(s, magnitude ^ -odd ^ drift_sign);
  return sample;
}

// 3.8.2: one Golomb-Rice coded sample difference (8 bits), the state adapted.
inline int ReadVlcSymbol(BitReader& br, VlcState& s) {
  const int drift_sign = (2 * s.drift + s.count()) >> 31;
  const std::uint32_t u = ReadRiceCode(br, s);
  const int v = (static_cast<int>(u >> 1) ^ -static_cast<int>(u & 1)) ^ drift_sign;
  const int out = static_cast<std::int8_t>(v + s.bias);
  Adapt(s, v);
  return out;
}

// The median of three, by masks: which sample is the median changes from one sample to the next,
// and the branch a compiler may make of the shared min and max would be mispredicted often.
inline int Median(int a, int b, int c) {
  const int d = a - b, d_neg = d >> 31;
  const int lo = b + (d & d_neg), hi = a - (d & d_neg);  // min(a, b), max(a, b)
  const int e = hi - c;
  const int mid = c + (e & (e >> 31));  // min(hi, c)
  const int f = lo - mid;
  return mid + (f & ~(f >> 31));  // max(lo, mid)
}

// 3.3: the median predictor from left, top and top-left.
inline int Predict(int left, int top, int top_left) {
  return Median(left, top, left + top - top_left);
}

// The context of a sample from its neighbours (8-bit samples), by a set's five tables in their
// unmasked layout (QuantSet::wide, each table's middle given); the two samples two away take
// part only in five-input sets.
template <bool kFive, typename Sum = int>
[[gnu::always_inline]] inline Sum Context(const std::int16_t* q, int left, int top_left, int top,
                                          int top_right, int left_left, int top_top) {
  Sum context = Sum{q[left - top_left]} + q[kWideTable + top_left - top] +
                q[2 * kWideTable + top - top_right];
  if constexpr (kFive) {
    context += Sum{q[3 * kWideTable + left_left - left]} + q[4 * kWideTable + top_top - top];
  }
  return context;
}

// A quantisation table set (4.9): five 256-entry tables, the contexts they give and their
// initial range coder states.
struct QuantSet {
  // The five tables, each over 2 x 256 entries (wide[t * kWideTable + 256 + d] = table t's entry
  // d & 0xFF), so that the difference d of two 8-bit samples indexes it as it is, with no mask:
  // the decoding loops' chain from one sample to the next is shorter by the mask.
  std::array<std::int16_t, 5 * kWideTable> wide{};
  int context_count = 0;
  bool five_inputs = false;                  // tables 3 and 4 (the samples two away) take part
  std::vector<std::uint8_t> initial_states;  // context_count x kContextSize
};

// A slice's contexts for the luma plane, carried to the next frame's slice of the same index.
struct SliceContexts {
  int quant = -1;
  std::vector<std::uint8_t> states;
  std::vector<VlcState> vlc;
};

// A decoded line of 16-bit samples into the output, through `map` when given. The lookups (a
// gather, which does not vectorise) go four to a 32-bit store, little-endian: one byte at a
// time, this loop took about a twentieth of the Golomb-Rice decode.
inline void OutputLine(const std::uint16_t* line, int w, const std::uint8_t* map,
                       std::uint8_t* out) {
  if (map == nullptr) {
    for (int i = 0; i < w; ++i) out[i] = static_cast<std::uint8_t>(line[i]);
    return;
  }
  int i = 0;
  if constexpr (std::endian::native == std::endian::little) {
    for (; i + 4 <= w; i += 4) {
      const std::uint32_t four = map[line[i]] | map[line[i + 1]] << 8 | map[line[i + 2]] << 16 |
                                 static_cast<std::uint32_t>(map[line[i + 3]]) << 24;
      std::memcpy(out + i, &four, 4);
    }
  }
  for (; i < w; ++i) out[i] = map[line[i]];
}

// A slice's three lines of 16-bit samples (the one decoded, the one above, the one above that)
// in a ring, each with 2 samples of padding at the left and 8 at the right (the run copies write
// into them). 16-bit: 8-bit sample stores may alias any memory, and the decoder's state would be
// reloaded after each. Both decoding loops walk the line above with one pointer `p`, the sample
// decoded being p[to_cur] (one pointer moving, not an index into three lines and its bound).
class SliceLines {
 public:
  SliceLines(std::vector<std::uint16_t>* storage, int w)
      : w_(w), line_size_(static_cast<std::size_t>(w) + kLeftPad + 8) {
    storage->assign(3 * line_size_, 0);
    base_ = storage->data();
  }
  struct Line {
    std::uint16_t* cur;    // the line decoded
    std::uint16_t* above;  // the line above, p's start; p's end is above + w
    std::ptrdiff_t to_cur, to_above2;
    int left, top_left;  // the first sample's neighbours
  };
  // Line y, its borders (3.1) set: left of it the sample above, right of the line above that
  // line's last sample.
  [[gnu::always_inline]] Line Begin(int y) const {
    std::uint16_t* const cur = At(y % 3);
    std::uint16_t* const above = At((y + 2) % 3);
    const std::uint16_t* const above2 = At((y + 1) % 3);
    cur[-1] = above[0];
    cur[-2] = 0;
    above[w_] = above[w_ - 1];
    return {cur, above, cur - above, above2 - above, cur[-1], above[-1]};
  }

 private:
  static constexpr int kLeftPad = 2;
  std::uint16_t* At(int i) const {
    return base_ + static_cast<std::size_t>(i) * line_size_ + kLeftPad;
  }
  int w_;
  std::size_t line_size_;
  std::uint16_t* base_ = nullptr;
};

// One slice's Golomb-Rice coded luma, w x h samples from `br`, into `out` (rows `stride` apart,
// through `map` when given); `lines_storage`: SliceLines's. Returns the line where the data ran
// out, or -1.
template <bool kFive>
[[gnu::always_inline]] inline int DecodeRiceSlice(BitReader br, const QuantSet& qs,
                                                  VlcState* const vlc, int w, int h,
                                                  std::vector<std::uint16_t>* lines_storage,
                                                  std::uint8_t* out, std::ptrdiff_t stride,
                                                  const std::uint8_t* map) {
  // Everything in locals (registers): 16-bit sample stores alias none of it.
  const std::int16_t* const q = qs.wide.data() + 256;
  const SliceLines lines(lines_storage, w);
  int run_index = 0;
  for (int y = 0; y < h; ++y) {
    const SliceLines::Line line = lines.Begin(y);
    std::uint16_t* p = line.above;
    std::uint16_t* const end = p + w;
    const std::ptrdiff_t to_cur = line.to_cur, to_prev2 = line.to_above2;
    int left = line.left, top_left = line.top_left, left_left = 0;
    while (p != end) {
      const int t = p[0];
      // Summed at pointer width: the context indexes the states with no sign extension.
      const std::ptrdiff_t context =
          Context<kFive, std::ptrdiff_t>(q, left, top_left, t, p[1], left_left, p[to_prev2]);
      if (context != 0) [[likely]] {
        const std::ptrdiff_t sign = context >> 63;
        const int sample = ReadRiceSample(br, vlc[(context ^ sign) - sign], static_cast<int>(sign),
                                          Predict(left, t, top_left));
        p[to_cur] = static_cast<std::uint16_t>(sample);
        left_left = left;
        left = sample;
        top_left = t;
        ++p;
        continue;
      }
      // Run mode (3.8.2.2): runs of samples equal to their prediction, each run length coded
      // with run_index's bits, until one ends with a coded difference.
      for (;;) {
        const int bits = kLog2Run[static_cast<std::size_t>(run_index)];
        const std::uint64_t window = br.Peek();
        const std::ptrdiff_t rest = end - p;
        std::ptrdiff_t run;
        const bool full = (window >> 63) != 0;
        if (full) {
          br.Skip(1);
          run = std::ptrdiff_t{1} << bits;
          if (run <= rest && run_index < 40) ++run_index;
        } else {
          br.Skip(1 + bits);
          run = TopBits(window << 1, bits);
          if (run_index > 0) --run_index;
        }
        std::ptrdiff_t n = std::min(run, rest);
        // Once left == top-left the prediction is the top sample.
        while (n > 0 && left != top_left) {
          const int top = p[0];
          const int sample = Predict(left, top, top_left);
          p[to_cur] = static_cast<std::uint16_t>(sample);
          left_left = left;
          left = sample;
          top_left = top;
          ++p;
          --n;
        }
        if (n > 0) {
          // Most runs are short: copied 8 samples at a time into the row's padding, no call.
          // The neighbours are taken from the row above, not reloaded from the stores.
          for (std::ptrdiff_t i = 0; i < n; i += 8) std::memcpy(p + to_cur + i, p + i, 16);
          left_left = n >= 2 ? p[n - 2] : left;
          p += n;
          left = top_left = p[-1];
        }
        if (p == end) break;  // the run (and run mode) ends with the line
        if (full) continue;
        // The run ends at this sample: its difference, never 0, follows.
        const int tt = p[0];
        const std::ptrdiff_t c =
            Context<kFive, std::ptrdiff_t>(q, left, top_left, tt, p[1], left_left, p[to_prev2]);
        int diff = ReadVlcSymbol(br, vlc[c < 0 ? -c : c]);
        if (diff >= 0) ++diff;
        if (c < 0) diff = -diff;
        const int sample = (Predict(left, tt, top_left) + diff) & 0xFF;
        p[to_cur] = static_cast<std::uint16_t>(sample);
        left_left = left;
        left = sample;
        top_left = tt;
        ++p;
        break;
      }
    }
    if (br.overrun()) return y;
    OutputLine(line.cur, w, map, out + y * stride);
  }
  return -1;
}

using RiceSliceDecoder = int (*)(BitReader, const QuantSet&, VlcState*, int, int,
                                 std::vector<std::uint16_t>*, std::uint8_t*, std::ptrdiff_t,
                                 const std::uint8_t*);

template <bool kFive>
int DecodeRiceSlicePortable(BitReader br, const QuantSet& qs, VlcState* vlc, int w, int h,
                            std::vector<std::uint16_t>* rows, std::uint8_t* out,
                            std::ptrdiff_t stride, const std::uint8_t* map) {
  return DecodeRiceSlice<kFive>(br, qs, vlc, w, h, rows, out, stride, map);
}

#ifdef LABIAL_FFV1_BIT_INSTRUCTIONS
// The same compiled for BMI1, BMI2 and LZCNT: on the chain from one code to the next, lzcnt
// counts the leading zeros in one operation (bsr and its fix-up take more), and the variable
// shifts need no count register.
template <bool kFive>
[[gnu::target("bmi,bmi2,lzcnt")]] int DecodeRiceSliceBitInstructions(
    BitReader br, const QuantSet& qs, VlcState* vlc, int w, int h, std::vector<std::uint16_t>* rows,
    std::uint8_t* out, std::ptrdiff_t stride, const std::uint8_t* map) {
  return DecodeRiceSlice<kFive>(br, qs, vlc, w, h, rows, out, stride, map);
}

// Whether the processor has BMI1, BMI2 (CPUID leaf 7, EBX bits 3 and 8) and LZCNT (leaf
// 0x80000001, ECX bit 5).
bool HasBitInstructions() {
  static const bool has = [] {
    unsigned a = 0, b = 0, c = 0, d = 0;
    if (__get_cpuid_count(7, 0, &a, &b, &c, &d) == 0) return false;
    const bool bmi = ((b >> 3) & 1) != 0, bmi2 = ((b >> 8) & 1) != 0;
    if (__get_cpuid(0x80000001, &a, &b, &c, &d) == 0) return false;
    return bmi && bmi2 && ((c >> 5) & 1) != 0;
  }();
  return has;
}
#else
bool HasBitInstructions() { return false; }
#endif

RiceSliceDecoder PickRiceSliceDecoder(bool five_inputs, bool bit_instructions) {
#ifdef LABIAL_FFV1_BIT_INSTRUCTIONS
  if (bit_instructions) {
    return five_inputs ? DecodeRiceSliceBitInstructions<true>
                       : DecodeRiceSliceBitInstructions<false>;
  }
#endif
  return five_inputs ? DecodeRiceSlicePortable<true> : DecodeRiceSlicePortable<false>;
}

}  // namespace

struct Ffv1LumaDecoder::Impl {
  Ffv1Config config;
  int width = 0, height = 0;
  std::vector<QuantSet> quant;
  StateTable default_table, custom_table;
  const StateTable* slice_table = nullptr;
  std::vector<SliceContexts> contexts;
  bool contexts_valid = false;  // the previous frame was decoded: a non-key frame may follow
  bool key_frame = false;
  std::array<std::uint8_t, 256> map_storage{};
  const std::uint8_t* output_map = nullptr;  // map_storage, or none
  std::vector<std::uint8_t> covered;

  bool ParseConfig(const std::uint8_t* data, std::size_t size, std::string* why);
  bool DecodeSlice(int index, const std::uint8_t* begin, std::size_t data_size,
                   std::size_t total_size, std::uint8_t* luma, std::ptrdiff_t stride,
                   std::string* error);
  std::vector<std::uint16_t> line_storage;  // SliceLines's
  std::vector<std::uint8_t> rice_bits;      // a slice's Golomb-Rice bits, padded (BitReader)
  bool bit_instructions = false;            // set_bit_instructions()
  template <bool kFive>
  bool DecodeRange(RangeDecoder& rc_in, const QuantSet& qs, std::uint8_t* states, int w, int h,
                   std::uint8_t* out, std::ptrdiff_t stride, std::string* error);
};

namespace {

// 4.9.1: one quantisation table, run-length coded; returns the number of distinct levels, 0 on
// invalid data.
int ReadQuantTable(RangeDecoder& rc, std::array<std::int16_t, 256>& table, int scale) {
  std::array<std::uint8_t, kContextSize> state;
  state.fill(128);
  int v = 0;
  for (int i = 0; i < 128;) {
    const int len = rc.Symbol(state.data(), false) + 1;
    if (len <= 0 || len > 128 - i || rc.overrun()) return 0;
    for (int j = 0; j < len; ++j)
      table[static_cast<std::size_t>(i++)] = static_cast<std::int16_t>(scale * v);
    ++v;
  }
  for (int i = 1; i < 128; ++i)
    table[static_cast<std::size_t>(256 - i)] =
        static_cast<std::int16_t>(-table[static_cast<std::size_t>(i)]);
  table[128] = static_cast<std::int16_t>(-table[127]);
  return 2 * v - 1;
}

}  // namespace

bool Ffv1LumaDecoder::Impl::ParseConfig(const std::uint8_t* data, std::size_t size,
                                        std::string* why) {
  auto fail = [why](std::string text) {
    *why = std::move(text);
    return false;
  };
  default_table = MakeStateTable(kDefaultStateTransition, false);
  if (data == nullptr || size < 4) return fail("no FFV1 configuration record (version 0 or 1)");
  RangeDecoder rc;
  if (!rc.Init(data, data + size - 4, &default_table)) {
    return fail("invalid FFV1 configuration record");
  }
  std::array<std::uint8_t, kContextSize> state;
  state.fill(128);
  Ffv1Config& c = config;
  c.version = rc.Symbol(state.data(), false);
  if (c.version != 3)
    return fail(fmt::format("FFV1 version {} (only 3 is decoded natively)", c.version));
  if (Crc32(data, size) != 0) return fail("FFV1 configuration record CRC mismatch");
  c.micro_version = rc.Symbol(state.data(), false);
  if (c.micro_version > 4) return fail(fmt::format("FFV1 micro version {}", c.micro_version));
  c.coder = rc.Symbol(state.data(), false);
  if (c.coder > 2) return fail(fmt::format("FFV1 coder type {}", c.coder));
  std::array<std::uint8_t, 256> one = kDefaultStateTransition;
  if (c.coder == 2) {
    for (int i = 1; i < 256; ++i) {
      one[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(
          rc.Symbol(state.data(), true) + kDefaultStateTransition[static_cast<std::size_t>(i)]);
    }
  }
  custom_table = MakeStateTable(one, true);
  slice_table = c.coder == 2 ? &custom_table : &default_table;
  c.colorspace = rc.Symbol(state.data(), false);
  c.bits_per_sample = rc.Symbol(state.data(), false);
  c.chroma_planes = rc.Bit(state.data()) != 0;
  c.chroma_h_shift = rc.Symbol(state.data(), false);
  c.chroma_v_shift = rc.Symbol(state.data(), false);
  c.transparency = rc.Bit(state.data()) != 0;
  c.num_h_slices = rc.Symbol(state.data(), false) + 1;
  c.num_v_slices = rc.Symbol(state.data(), false) + 1;
  if (c.colorspace != 0) return fail(fmt::format("FFV1 colorspace {} (RGB)", c.colorspace));
  if (c.bits_per_sample != 8)
    return fail(fmt::format("FFV1 with {} bits per sample", c.bits_per_sample));
  if (c.chroma_h_shift > 4 || c.chroma_v_shift > 4) return fail("invalid FFV1 chroma subsampling");
  if (c.transparency && !c.chroma_planes) return fail("FFV1 grey with transparency");
  if (c.num_h_slices < 1 || c.num_h_slices > width || c.num_v_slices < 1 ||
      c.num_v_slices > height) {
    return fail("invalid FFV1 slice layout");
  }
  c.quant_table_count = rc.Symbol(state.data(), false);
  if (c.quant_table_count < 1 || c.quant_table_count > kMaxQuantTables) {
    return fail("invalid FFV1 quantisation table count");
  }
  quant.assign(static_cast<std::size_t>(c.quant_table_count), QuantSet());
  for (QuantSet& qs : quant) {
    std::array<std::array<std::int16_t, 256>, 5> tables{};
    long long product = 1;
    for (int i = 0; i < 5; ++i) {
      const int levels =
          ReadQuantTable(rc, tables[static_cast<std::size_t>(i)], static_cast<int>(product));
      if (levels <= 0) return fail("invalid FFV1 quantisation table");
      product *= levels;
      if (product > 2 * kMaxContexts) return fail("FFV1 quantisation with too many contexts");
    }
    qs.context_count = static_cast<int>((product + 1) / 2);
    qs.five_inputs = tables[3][127] != 0 || tables[4][127] != 0;
    for (std::size_t t = 0; t < 5; ++t) {
      for (std::size_t i = 0; i < kWideTable; ++i)
        qs.wide[t * kWideTable + i] = tables[t][i & 0xFF];
    }
    qs.initial_states.assign(static_cast<std::size_t>(qs.context_count) * kContextSize, 128);
  }
  std::vector<std::array<std::uint8_t, kContextSize>> delta_states(kContextSize);
  for (auto& s : delta_states) s.fill(128);
  for (QuantSet& qs : quant) {
    if (rc.Bit(state.data()) == 0) continue;
    for (int j = 0; j < qs.context_count; ++j) {
      for (int k = 0; k < kContextSize; ++k) {
        const int pred =
            j > 0 ? qs.initial_states[static_cast<std::size_t>((j - 1) * kContextSize + k)] : 128;
        qs.initial_states[static_cast<std::size_t>(j * kContextSize + k)] =
            static_cast<std::uint8_t>(
                (pred + rc.Symbol(delta_states[static_cast<std::size_t>(k)].data(), true)) & 0xFF);
      }
    }
  }
  c.ec = rc.Symbol(state.data(), false);
  if (c.micro_version > 2) c.intra = rc.Symbol(state.data(), false);
  if (c.ec > 1) return fail(fmt::format("FFV1 error correction type {}", c.ec));
  if (rc.overrun()) return fail("truncated FFV1 configuration record");
  return true;
}

template <bool kFive>
bool Ffv1LumaDecoder::Impl::DecodeRange(RangeDecoder& rc_in, const QuantSet& qs,
                                        std::uint8_t* states, int w, int h, std::uint8_t* out,
                                        std::ptrdiff_t stride, std::string* error) {
  const SliceLines lines(&line_storage, w);
  // Locals, not members: the decoder's state stays in registers.
  RangeDecoder rc = rc_in;
  const std::int16_t* const q = qs.wide.data() + 256;
  for (int y = 0; y < h; ++y) {
    const SliceLines::Line line = lines.Begin(y);
    std::uint16_t* p = line.above;
    std::uint16_t* const end = p + w;
    const std::ptrdiff_t to_cur = line.to_cur, to_prev2 = line.to_above2;
    // The left and top-left samples travel in registers (the left one is the last decoded).
    int left = line.left, top_left = line.top_left, left_left = 0;
    for (; p != end; ++p) {
      const int t = p[0];
      // At int width here: GCC makes the range coder's loop slower at pointer width (measured).
      const int context = Context<kFive>(q, left, top_left, t, p[1], left_left, p[to_prev2]);
      const int sign = context >> 31;
      const int diff = rc.Symbol(states + ((context ^ sign) - sign) * kContextSize, true);
      const int sample = (Predict(left, t, top_left) + ((diff ^ sign) - sign)) & 0xFF;
      p[to_cur] = static_cast<std::uint16_t>(sample);
      left_left = left;
      left = sample;
      top_left = t;
    }
    if (rc.overrun()) {
      *error = fmt::format("the slice's data ends before line {}", y);
      return false;
    }
    OutputLine(line.cur, w, output_map, out + y * stride);
  }
  return true;
}

bool Ffv1LumaDecoder::Impl::DecodeSlice(int index, const std::uint8_t* begin, std::size_t data_size,
                                        std::size_t total_size, std::uint8_t* luma,
                                        std::ptrdiff_t stride, std::string* error) {
  const Ffv1Config& c = config;
  RangeDecoder rc;
  // The range coder may look ahead into the slice's trailer (as the reference decoder allows).
  if (!rc.Init(begin, begin + total_size, index == 0 ? &default_table : slice_table)) {
    *error = "invalid range coder start";
    return false;
  }
  if (index == 0) {
    std::uint8_t key_state = 128;
    key_frame = rc.Bit(&key_state) != 0;
    if (!key_frame && !contexts_valid) {
      *error = "a non-key frame without the frame before it";
      return false;
    }
    rc.set_table(slice_table);
  }
  // 4.5: the slice header.
  std::array<std::uint8_t, kContextSize> state;
  state.fill(128);
  const int sx = rc.Symbol(state.data(), false);
  const int sy = rc.Symbol(state.data(), false);
  const int sw = rc.Symbol(state.data(), false) + 1;
  const int sh = rc.Symbol(state.data(), false) + 1;
  if (sx < 0 || sy < 0 || sw < 1 || sh < 1 || sx > c.num_h_slices - sw ||
      sy > c.num_v_slices - sh) {
    *error = fmt::format("slice position {},{} size {}x{} outside the {}x{} slice grid", sx, sy, sw,
                         sh, c.num_h_slices, c.num_v_slices);
    return false;
  }
  const int plane_count = 2 + (c.transparency ? 1 : 0);  // version 3: 2 even for grey
  int quant_index = 0;
  for (int p = 0; p < plane_count; ++p) {
    const int qi = rc.Symbol(state.data(), false);
    if (qi < 0 || qi >= c.quant_table_count) {
      *error = fmt::format("quantisation table {} of {}", qi, c.quant_table_count);
      return false;
    }
    if (p == 0) quant_index = qi;
  }
  rc.Symbol(state.data(), false);  // picture structure
  rc.Symbol(state.data(), false);  // sample aspect ratio
  rc.Symbol(state.data(), false);
  if (rc.overrun()) {
    *error = "truncated slice header";
    return false;
  }
  // Slices cover the frame's slice grid once each.
  for (int gy = sy; gy < sy + sh; ++gy) {
    for (int gx = sx; gx < sx + sw; ++gx) {
      std::uint8_t& cell = covered[static_cast<std::size_t>(gy * c.num_h_slices + gx)];
      if (cell != 0) {
        *error = fmt::format("slice overlaps another at {},{}", gx, gy);
        return false;
      }
      cell = 1;
    }
  }
  const auto px = [&](int i, int n, int size) {
    return static_cast<int>(static_cast<long long>(i) * size / n);
  };
  const int x0 = px(sx, c.num_h_slices, width), x1 = px(sx + sw, c.num_h_slices, width);
  const int y0 = px(sy, c.num_v_slices, height), y1 = px(sy + sh, c.num_v_slices, height);
  const int w = x1 - x0, h = y1 - y0;
  if (w <= 0 || h <= 0) {
    *error = "empty slice";
    return false;
  }
  // Contexts: reset on key frames, else the previous frame's for this slice.
  if (static_cast<std::size_t>(index) >= contexts.size()) {
    if (!key_frame) {
      *error = "more slices than in the frame before";
      return false;
    }
    contexts.resize(static_cast<std::size_t>(index) + 1);
  }
  SliceContexts& sc = contexts[static_cast<std::size_t>(index)];
  const QuantSet& qs = quant[static_cast<std::size_t>(quant_index)];
  if (key_frame) {
    sc.quant = quant_index;
    if (c.coder == 0) {
      sc.vlc.assign(static_cast<std::size_t>(qs.context_count), VlcState());
    } else {
      sc.states = qs.initial_states;
    }
  } else if (sc.quant != quant_index) {
    *error = "quantisation table changed in a non-key frame";
    return false;
  }
  std::uint8_t* out = luma + y0 * stride + x0;
  if (c.coder == 0) {
    if (c.micro_version > 1) {
      std::uint8_t end_state = 129;
      rc.Bit(&end_state);
    }
    // The Golomb-Rice bits start where the range coded header ends: one byte before the range
    // decoder's read position.
    const std::uint8_t* bits = rc.position() - 1;
    if (rc.overrun() || bits > begin + data_size) {
      *error = "truncated slice header";
      return false;
    }
    const std::size_t bits_size = static_cast<std::size_t>(begin + data_size - bits);
    rice_bits.resize(bits_size + RicePadding(w));
    std::memcpy(rice_bits.data(), bits, bits_size);
    std::memset(rice_bits.data() + bits_size, 0, rice_bits.size() - bits_size);
    BitReader br;
    br.Init(rice_bits.data(), bits_size);
    const int failed_line = PickRiceSliceDecoder(qs.five_inputs, bit_instructions)(
        br, qs, sc.vlc.data(), w, h, &line_storage, out, stride, output_map);
    if (failed_line >= 0) {
      *error = fmt::format("the slice's data ends before line {}", failed_line);
      return false;
    }
    return true;
  }
  return qs.five_inputs ? DecodeRange<true>(rc, qs, sc.states.data(), w, h, out, stride, error)
                        : DecodeRange<false>(rc, qs, sc.states.data(), w, h, out, stride, error);
}

Ffv1LumaDecoder::Ffv1LumaDecoder() : impl_(std::make_unique<Impl>()) {}
Ffv1LumaDecoder::~Ffv1LumaDecoder() = default;

std::unique_ptr<Ffv1LumaDecoder> Ffv1LumaDecoder::Create(const std::uint8_t* extradata,
                                                         std::size_t size, int width, int height,
                                                         std::string* why_not) {
  std::string why;
  if (width <= 0 || height <= 0 || width > (1 << 16) || height > (1 << 16)) {
    if (why_not != nullptr) *why_not = "frame size out of range";
    return nullptr;
  }
  std::unique_ptr<Ffv1LumaDecoder> decoder(new Ffv1LumaDecoder());
  decoder->impl_->width = width;
  decoder->impl_->height = height;
  decoder->impl_->bit_instructions = HasBitInstructions();
  if (!decoder->impl_->ParseConfig(extradata, size, &why)) {
    if (why_not != nullptr) *why_not = why;
    return nullptr;
  }
  return decoder;
}

const Ffv1Config& Ffv1LumaDecoder::config() const { return impl_->config; }
int Ffv1LumaDecoder::width() const { return impl_->width; }
int Ffv1LumaDecoder::height() const { return impl_->height; }
bool Ffv1LumaDecoder::key_frame() const { return impl_->key_frame; }

void Ffv1LumaDecoder::set_output_map(const std::uint8_t* map) {
  if (map == nullptr) {
    impl_->output_map = nullptr;
    return;
  }
  std::copy(map, map + 256, impl_->map_storage.begin());
  impl_->output_map = impl_->map_storage.data();
}

void Ffv1LumaDecoder::set_bit_instructions(bool use) {
  impl_->bit_instructions = use && HasBitInstructions();
}

bool Ffv1LumaDecoder::bit_instructions() const { return impl_->bit_instructions; }

void Ffv1LumaDecoder::Reset() {
  impl_->contexts_valid = false;
  impl_->contexts.clear();
}

bool Ffv1LumaDecoder::Decode(const std::uint8_t* packet, std::size_t size, std::uint8_t* luma,
                             std::ptrdiff_t stride, std::string* error) {
  Impl& d = *impl_;
  const Ffv1Config& c = d.config;
  const std::size_t trailer = 3 + 5 * static_cast<std::size_t>(c.ec);
  const std::size_t max_slices = static_cast<std::size_t>(c.num_h_slices) * c.num_v_slices;
  // 4.6: slices are found from the end, each by the size in its trailer.
  struct Slice {
    std::size_t begin, data_size;
  };
  std::vector<Slice> slices;
  std::size_t end = size;
  bool ok = packet != nullptr && size > 0;
  if (!ok) *error = "empty packet";
  while (ok && end > 0) {
    if (end < trailer) {
      *error = "slice sizes do not add up to the packet";
      ok = false;
      break;
    }
    const std::size_t data_size = ReadBe24(packet + end - trailer);
    if (data_size == 0 || data_size + trailer > end || slices.size() == max_slices) {
      *error = "slice sizes do not add up to the packet";
      ok = false;
      break;
    }
    end -= data_size + trailer;
    slices.push_back({end, data_size});
  }
  std::reverse(slices.begin(), slices.end());
  d.covered.assign(max_slices, 0);
  for (std::size_t i = 0; ok && i < slices.size(); ++i) {
    const Slice& s = slices[i];
    const std::uint8_t* begin = packet + s.begin;
    if (c.ec != 0) {
      if (Crc32(begin, s.data_size + trailer) != 0) {
        *error = fmt::format("slice {}: CRC mismatch (damaged data)", i);
        ok = false;
        break;
      }
      if (begin[s.data_size + 3] != 0) {
        *error = fmt::format("slice {}: error status {}", i, begin[s.data_size + 3]);
        ok = false;
        break;
      }
    }
    std::string what;
    if (!d.DecodeSlice(static_cast<int>(i), begin, s.data_size, s.data_size + trailer, luma, stride,
                       &what)) {
      *error = fmt::format("slice {}: {}", i, what);
      ok = false;
    }
  }
  if (ok && std::find(d.covered.begin(), d.covered.end(), 0) != d.covered.end()) {
    *error = "the slices do not cover the frame";
    ok = false;
  }
  if (ok && !d.key_frame && slices.size() != d.contexts.size()) {
    *error = "not as many slices as in the frame before";
    ok = false;
  }
  if (ok && d.key_frame) d.contexts.resize(slices.size());
  d.contexts_valid = ok;
  return ok;
}

}  // namespace labial::capture
