#pragma once
/// Seeded, local random generators: one per noise source, derived from the scenario seed.

#include <cmath>
#include <cstdint>
#include <random>
#include <string_view>

namespace lb {

/// Derives an independent 64-bit seed for the stream called `stream` from `seed`
/// (FNV-1a over the name, mixed with splitmix64), so adding a noise source never shifts
/// the numbers another source draws.
inline uint64_t DeriveSeed(uint64_t seed, std::string_view stream) {
  uint64_t h = 1469598103934665603ull;
  for (char c : stream) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  uint64_t z = seed ^ h;
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// A deterministic normal-noise stream. std::mt19937_64 is specified bit-exactly; the normal
/// variate is produced here by Box-Muller (std::normal_distribution is not portable across
/// standard libraries).
class NoiseStream {
 public:
  NoiseStream() = default;
  explicit NoiseStream(uint64_t seed) : engine_(seed) {}
  /// A standard normal variate.
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    constexpr double kTwoPi = 6.283185307179586476925;
    double u1 = 0;
    do {
      u1 = Uniform();
    } while (u1 <= 0.0);
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(kTwoPi * u2);
    has_spare_ = true;
    return r * std::cos(kTwoPi * u2);
  }
  /// Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 engine_{0};
  double spare_ = 0;
  bool has_spare_ = false;
};

/// One sample of white measurement noise: `std` times a standard normal variate plus `bound`
/// times a variate uniform on [-1, 1) (so uniform noise on +-bound has the standard deviation
/// bound/sqrt(3)). A term whose coefficient is zero draws nothing from the stream, so a source
/// with only Gaussian noise draws exactly what it drew before the uniform option existed.
inline double NoiseSample(NoiseStream& stream, double std, double bound) {
  double value = 0;
  if (std > 0) value += std * stream.Normal();
  if (bound > 0) value += bound * (2.0 * stream.Uniform() - 1.0);
  return value;
}

}  // namespace lb
