// vantage: one binary, several commands.
//
//   vantage query SCENE --points FILE ...   visibility of given points
//   vantage solve [SCENE] ...               psi on the grid, volume + stats output
//   vantage viewshed DEM --observer X,Y ... viewshed of a heightfield DEM (GeoTIFF, .hgt, .asc, ...)
//   vantage contours SCENE|DEM --out ...    horizons and terminators (JSON; GeoJSON for a DEM)
//   vantage track SCENE --trajectory FILE --out ...  contours advected along a trajectory (JSON)
//   vantage gui [SCENE] ...                 the interactive viewer (also: no command at all)
//   vantage render [SCENE] --screenshot OUT.png ...  one frame offscreen to a PNG
//
// Each command lives in app/cli/<name>.{h,cpp} with an add<Name>Command() that declares its
// options and a run<Name>() that does the work; to add one (gui, render, ...), register it below
// and add a line to the dispatch. Errors: "vantage: error: ..." on stderr; exit 1 for bad input,
// 2 for command-line usage errors.
#include "app/cli/common.h"
#include "app/cli/contours.h"
#include "app/cli/mpi_ranks.h"
#include "app/cli/query.h"
#include "app/cli/solve.h"
#include "app/cli/track.h"
#include "app/cli/viewshed.h"
#include "app/gui/gui_commands.h"  // gui, render

#include "engine/error.h"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <new>

namespace {

using namespace vantage::cli;

int reportParseError(const CLI::App& app, const CLI::ParseError& e) {
    // Under mpirun every rank parses the same line: rank 0 alone prints.
    if (mpiRank() != 0) return e.get_exit_code() == int(CLI::ExitCodes::Success) ? kExitOk : kExitUsage;
    // --help / --help-all: CLI11 prints the help of the selected command on stdout.
    if (e.get_exit_code() == int(CLI::ExitCodes::Success)) return app.exit(e);
    std::cerr << kErrorPrefix << e.what() << "\n";
    std::string cmd = "vantage";
    for (const CLI::App* sub : app.get_subcommands()) cmd += " " + sub->get_name();
    std::cerr << "Run '" << cmd << " --help' for usage.\n";
    return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
    // MPI_Init only when started by mpirun (app/cli/mpi_ranks.h): otherwise a plain process.
    MpiSession mpiSession(argc, argv);
    CLI::App app{"vantage: visibility from a vantage point in a level set framework\n"
                 "(Tsai, Cheng, Osher, Burchard & Sapiro, JCP 2004)",
                 "vantage"};
    app.require_subcommand(0, 1);
    app.set_help_all_flag("--help-all", "Print help for all commands and exit");

    QueryOptions queryOpts;
    SolveOptions solveOpts;
    CLI::App* query = addQueryCommand(app, queryOpts);
    CLI::App* solve = addSolveCommand(app, solveOpts);
    ViewshedCommandOptions viewshedOpts;
    CLI::App* viewshed = addViewshedCommand(app, viewshedOpts);
    ContoursCommandOptions contoursOpts;
    CLI::App* contours = addContoursCommand(app, contoursOpts);
    TrackCommandOptions trackOpts;
    CLI::App* track = addTrackCommand(app, trackOpts);
    vantage::gui::GuiCommands guiCmds;  // `gui`, `render`; no command: the GUI
    vantage::gui::addGuiCommands(app, guiCmds);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return reportParseError(app, e);
    }

    try {
        if (mpiSize() > 1 && !viewshed->parsed())  // across ranks: viewshed only
            return refuseOnRanks(app.get_subcommands().empty() ? "gui" : app.get_subcommands()[0]->get_name(), std::cerr);
        if (query->parsed()) return runQuery(queryOpts, std::cin, std::cout, std::cerr);
        if (solve->parsed()) return runSolve(solveOpts, std::cout, std::cerr);
        if (viewshed->parsed()) return runViewshedOnRanks(viewshedOpts, std::cout, std::cerr);
        if (contours->parsed()) return runContours(contoursOpts, std::cout, std::cerr);
        if (track->parsed()) return runTrack(trackOpts, std::cin, std::cout, std::cerr);
        if (auto rc = vantage::gui::runGuiCommands(app, guiCmds, std::cout, std::cerr)) return *rc;
        std::cout << app.help();
        return kExitOk;
    } catch (const vantage::InputError& e) {
        std::cerr << kErrorPrefix << e.what() << "\n";
    } catch (const std::bad_alloc&) {
        std::cerr << kErrorPrefix << "out of memory (try a smaller --resolution)\n";
    } catch (const std::exception& e) {
        std::cerr << kErrorPrefix << e.what() << "\n";
    } catch (...) {
        std::cerr << kErrorPrefix << "unknown internal error\n";
    }
    return kExitInputError;
}
