// vcmp command-line tool: thin front end over the library. Exit status: 0 success,
// 1 a well-formed request that failed (e.g. unsolved), 2 bad input.
#include <iostream>
#include <sstream>

#include "command.hpp"
#include "vcmp/robot/model.hpp"

namespace vcmp::cli {

std::vector<Command>& commands() {
  static std::vector<Command> all;
  return all;
}

std::vector<double> parse_vector(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos)
      throw Error(what + "[" + std::to_string(out.size()) + "] = '" + item + "' is not a number");
    out.push_back(v);
  }
  return out;
}

}  // namespace vcmp::cli

int main(int argc, char** argv) {
  CLI::App app{"vcmp: vectorized constrained motion planning"};
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, std::function<int()>>> runs;
  for (auto& c : vcmp::cli::commands()) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    runs.emplace_back(sub, c.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    for (auto& [sub, run] : runs)
      if (*sub) return run();
  } catch (const std::exception& e) {
    std::cerr << "vcmp: error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
