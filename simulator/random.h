#ifndef LABIAL_SIMULATOR_RANDOM_H_
#define LABIAL_SIMULATOR_RANDOM_H_

#include <cmath>
#include <cstdint>
#include <string_view>

namespace labial::sim {

// A small, portable pseudo-random generator (xoshiro256**, seeded through splitmix64) with its own
// uniform and normal draws, so that the same seed gives the same corpus on every platform and
// standard library (std::normal_distribution is implementation-defined).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    for (auto& s : state_) s = SplitMix(&seed);
  }
  // A generator for one named part of a run (an item, a camera), independent of the order in
  // which parts are generated: the corpus is the same for any thread count.
  static Rng ForPart(std::uint64_t seed, std::string_view part) {
    std::uint64_t h = 1469598103934665603ULL ^ seed;  // FNV-1a over the part name
    for (char c : part) {
      h ^= static_cast<unsigned char>(c);
      h *= 1099511628211ULL;
    }
    return Rng(h ^ (seed * 0x9E3779B97F4A7C15ULL));
  }

  std::uint64_t Next() {
    const std::uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal (Box-Muller; the second value is discarded for simplicity).
  double Normal() {
    double u1 = Uniform();
    while (u1 <= 0.0) u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double Normal(double mean, double sd) { return mean + sd * Normal(); }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t SplitMix(std::uint64_t* x) {
    std::uint64_t z = (*x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_[4];
};

}  // namespace labial::sim

#endif  // LABIAL_SIMULATOR_RANDOM_H_
