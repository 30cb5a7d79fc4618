// The `marginal` command: parses the command line and dispatches to one verb per file.
// Errors are printed on one line to stderr with a non-zero exit status (Cli.hpp).
#include <iostream>

#include "Cli.hpp"
#include "marginal/Version.hpp"
#include "marginal/core/HugePages.hpp"

int main(int argc, char** argv) {
    marginal::restartWithHugePages(argv);  // returns unless the program restarts itself
    using namespace marginal::cli;
    CLI::App app{
        "marginal — mechanics of marginal solids: soft-sphere packings near jamming, spring\n"
        "networks near isostaticity, fibre networks. Units: contact stiffness k = 1, small\n"
        "particle diameter d = 1 (radii 0.5 / 0.7), microscopic time tau1 = 1.\n"
        "Files: .h5/.hdf5 are HDF5, anything else the text format of docs/formats.md.\n"
        "Run `marginal VERB --help` for each verb.",
        "marginal"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string(marginal::kVersion));
    std::vector<Command> cmds;
    addPack(app, cmds);
    addRelax(app, cmds);
    addInfo(app, cmds);
    addExport(app, cmds);
    addLinear(app, cmds);
    addModes(app, cmds);
    addRheology(app, cmds);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "marginal: " << e.what() << " (see marginal --help)" << std::endl;
        return kUsage;
    }
    for (auto& c : cmds) {
        if (!c.app->parsed()) continue;
        try {
            return c.run();
        } catch (const marginal::ConvergenceError& e) {
            if (stderrIsTerminal()) std::cerr << "\n";  // end the progress line
            std::cerr << "marginal " << c.app->get_name() << ": error: " << e.what() << std::endl;
            return kNotConverged;
        } catch (const marginal::Error& e) {
            std::cerr << "marginal " << c.app->get_name() << ": error: " << e.what() << std::endl;
            return kError;
        } catch (const std::exception& e) {
            std::cerr << "marginal " << c.app->get_name() << ": error: " << e.what() << std::endl;
            return kError;
        }
    }
    return kUsage;
}
