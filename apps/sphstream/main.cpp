// sphstream: a thin layer of subcommands over the libraries.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "apps/sphstream/commands.h"
#include "apps/sphstream/store_commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "sphstream: out-of-core streaming volume renderer for SPH particle data "
      "(Fraedrich, Auer and Westermann 2010)"};
  app.require_subcommand(1);
  sphstream::app::add_render_command(app);
  sphstream::app::add_fly_command(app);
  sphstream::app::add_view_command(app);
  sphstream::app::add_generate_command(app);
  sphstream::app::add_compare_command(app);
  sphstream::app::add_preprocess_command(app);
  sphstream::app::add_info_command(app);
  sphstream::app::add_verify_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphstream: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
