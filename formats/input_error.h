// InputError: bad input, reported as one line naming the file, the field and the first bad
// index. The program prints what() and exits non-zero; nothing is written to the output path.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace sphstream::formats {

class InputError : public std::runtime_error {
 public:
  // "FILE: FIELD[INDEX]: WHAT", or "FILE: FIELD: WHAT" when index < 0, or "FILE: WHAT" when the
  // field is empty.
  InputError(const std::string& file, const std::string& field, std::int64_t index,
             const std::string& what);
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace sphstream::formats
