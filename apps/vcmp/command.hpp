// Subcommand registry: each apps/vcmp/cmd_*.cpp registers one subcommand at static-init time.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace vcmp::cli {

struct Command {
  std::string name, help;
  /// Adds options to the subcommand; returns the function run when it is chosen (exit status).
  std::function<std::function<int()>(CLI::App&)> setup;
};

std::vector<Command>& commands();

struct Register {
  explicit Register(Command c) { commands().push_back(std::move(c)); }
};

/// Parses "a,b,c" into numbers; throws vcmp::Error naming `what` and the index.
std::vector<double> parse_vector(const std::string& text, const std::string& what);

}  // namespace vcmp::cli
