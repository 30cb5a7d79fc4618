// Verbs of the modes area (registered from main.cpp).
#include "Cli.hpp"

namespace marginal::cli {

void addModes(CLI::App&, std::vector<Command>&) {}

}  // namespace marginal::cli
