#include "formats/input_error.h"

namespace sphstream::formats {

namespace {
std::string format_message(const std::string& file, const std::string& field, std::int64_t index,
                           const std::string& what) {
  // Built by append(): GCC 12 warns falsely (-Wrestrict) on chained operator+ here.
  std::string m;
  m.append(file).append(": ");
  if (!field.empty()) {
    m.append(field);
    if (index >= 0) m.append("[").append(std::to_string(index)).append("]");
    m.append(": ");
  }
  m.append(what);
  return m;
}
}  // namespace

InputError::InputError(const std::string& file, const std::string& field, std::int64_t index,
                       const std::string& what)
    : std::runtime_error(format_message(file, field, index, what)) {}

}  // namespace sphstream::formats
