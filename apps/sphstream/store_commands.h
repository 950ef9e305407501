// The LOD store subcommands: `sphstream preprocess` (snapshots -> store), `sphstream info`
// (header and tree statistics) and `sphstream verify` (every checksum and invariant; non-zero
// exit naming the first bad node). Wired into main.cpp beside commands.h.
#pragma once

#include <CLI/CLI.hpp>

namespace sphstream::app {

void add_preprocess_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_verify_command(CLI::App& app);

}  // namespace sphstream::app
