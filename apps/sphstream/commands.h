// The subcommands of the sphstream program; each adds itself to the CLI11 app and runs from its
// callback. Errors are thrown (formats::InputError for bad input) and reported by main() as one
// line on stderr with a non-zero exit.
#pragma once

#include <CLI/CLI.hpp>

namespace sphstream::app {

void add_render_command(CLI::App& app);
void add_generate_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_fly_command(CLI::App& app);
void add_view_command(CLI::App& app);

}  // namespace sphstream::app
