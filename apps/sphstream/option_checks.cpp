#include "apps/sphstream/option_checks.h"

#include <cmath>
#include <cstdlib>
#include <functional>
#include <stdexcept>

#include <fmt/format.h>

#include "apps/sphstream/render_options.h"
#include "preprocess/memory_budget.h"

namespace sphstream::app {
namespace {

// A validator of the number in the option's text: "" when `ok` accepts it, else why not.
CLI::Validator number_check(std::function<bool(double)> ok, const std::string& want) {
  return CLI::Validator(
      [ok, want](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "'" + text + "' is not a number";
        if (!std::isfinite(v)) return "'" + text + "' is not finite";
        if (!ok(v)) return "'" + text + "' is not " + want;
        return "";
      },
      want);
}

}  // namespace

CLI::Validator finite() {
  return number_check([](double) { return true; }, "a finite number");
}
CLI::Validator at_least(double lo) {
  return number_check([lo](double v) { return v >= lo; }, fmt::format(">= {}", lo));
}
CLI::Validator above(double lo) {
  return number_check([lo](double v) { return v > lo; }, fmt::format("> {}", lo));
}
CLI::Validator between(double lo, double hi) {
  return number_check([lo, hi](double v) { return v >= lo && v <= hi; },
                      fmt::format("in [{}, {}]", lo, hi));
}
CLI::Validator open_between(double lo, double hi) {
  return number_check([lo, hi](double v) { return v > lo && v < hi; },
                      fmt::format("in ({}, {})", lo, hi));
}

CLI::Validator look_number(const runtime::LookNumber& n) {
  return number_check([&n](double v) { return n.accepts(v); }, n.wants());
}

std::uint64_t size_option(const std::string& option, const std::string& text, bool zero_ok) {
  if (zero_ok && text == "0") return 0;
  std::uint64_t bytes = 0;
  try {
    bytes = preprocess::parse_size(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(option + ": " + e.what());
  }
  const std::uint64_t ram = physical_memory();
  if (bytes > ram)
    throw std::invalid_argument(fmt::format("{} {}: more than this machine's {:.1f} GiB of RAM",
                                            option, text, ram / double(1 << 30)));
  return bytes;
}

}  // namespace sphstream::app
