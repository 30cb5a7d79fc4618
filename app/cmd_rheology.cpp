// Verbs of the rheology area (registered from main.cpp).
#include "Cli.hpp"

namespace marginal::cli {

void addRheology(CLI::App&, std::vector<Command>&) {}

}  // namespace marginal::cli
