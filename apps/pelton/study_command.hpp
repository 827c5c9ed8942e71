#pragma once
// `pelton study`: registered on the app; after parsing, `action` is set when the
// subcommand was given, and running it runs the study and gives the exit code.
#include <CLI/CLI.hpp>

#include <functional>

void add_study_command(CLI::App& app, std::function<int()>& action);
