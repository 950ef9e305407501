// Checks of numeric command-line options. CLI11's own Range lets NaN through (every comparison
// with NaN is false), and an unchecked NaN or infinity turns into an all-NaN image or an error
// that no longer names the option; these refuse it at parsing, as "--OPTION: ...".
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "runtime/stream/look.h"

namespace sphstream::app {

CLI::Validator finite();                                   // any finite number
CLI::Validator at_least(double lo);                        // finite, >= lo
CLI::Validator above(double lo);                           // finite, > lo
CLI::Validator between(double lo, double hi);              // finite, in [lo, hi]
CLI::Validator open_between(double lo, double hi);         // finite, in (lo, hi)
CLI::Validator look_number(const runtime::LookNumber& n);  // what n accepts (look.h)

// A size option (like 512M, 2G, or bytes) as bytes; "0" is 0 where `zero_ok`. Refuses, naming
// `option`, what parse_size refuses and sizes above the machine's RAM (physical_memory()).
std::uint64_t size_option(const std::string& option, const std::string& text, bool zero_ok);

}  // namespace sphstream::app
