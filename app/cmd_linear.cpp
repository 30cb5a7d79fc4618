// Verbs of the linear area (registered from main.cpp).
#include "Cli.hpp"

namespace marginal::cli {

void addLinear(CLI::App&, std::vector<Command>&) {}

}  // namespace marginal::cli
