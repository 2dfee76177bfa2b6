#pragma once
/// Errors raised while loading and building (never inside the step loop).

#include <stdexcept>
#include <string>

namespace lb {

/// A configuration or usage error: bad input the user can fix. The message names the file,
/// line and key where known, what was expected and what is allowed. Maps to exit code 2.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message) : std::runtime_error(message) {}
};

/// A ConfigError about one key of a struct being validated (its `Validate()`): `key` is the
/// TOML path below the struct's table ("reference", "controllers[1].label"), so the reader can
/// place the message at that key's file:line:col instead of the table's.
class KeyError : public ConfigError {
 public:
  KeyError(std::string key, const std::string& message)
      : ConfigError(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

}  // namespace lb
