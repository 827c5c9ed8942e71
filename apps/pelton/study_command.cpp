// `pelton study STUDY.toml [--output DIR] [--repeat N] [--no-plot]` (docs/studies.md).
#include "study_command.hpp"

#include <filesystem>
#include <memory>
#include <string>

#include "pelton/study.hpp"
#include "pelton/user_input.hpp"

void add_study_command(CLI::App& app, std::function<int()>& action) {
  struct Args {
    std::string file, output;
    int repeat = 0;
    bool no_plot = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "study", "Run a sweep of scenes and overrides: study.csv, work_precision.png (L1(rho) against wall time), report.md");
  cmd->add_option("study", args->file, "study file (TOML, see docs/studies.md)")->required();
  cmd->add_option("-o,--output", args->output, "output folder (default: a folder named after the study file)");
  cmd->add_option("--repeat", args->repeat, "runs of each point, median wall time reported (default: the file's study.repeat)")
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--no-plot", args->no_plot, "do not draw work_precision.png");
  cmd->callback([args, &action] {
    action = [args] {
      // The study file must be a regular file (a FIFO would block) and the output folder
      // able to take the results, before any run starts (user_input.hpp).
      (void)pelton::read_input_file(args->file, "study file", std::size_t{16} << 20);
      const std::filesystem::path out =
          args->output.empty() ? std::filesystem::path(args->file).stem() : std::filesystem::path(args->output);
      pelton::check_output_folder(out, "--output", {"study.csv", "work_precision.png", "report.md"});
      if (const std::string kind = pelton::file_kind(out / "runs"); kind != "missing" && kind != "a directory")
        throw pelton::PathError(pelton::escape_user(
            "error: --output " + out.string() + ": runs in it is " + kind + "; the study writes its runs there"));
      pelton::StudyOptions opt;
      opt.output_dir = args->output;
      if (args->repeat > 0) opt.repeat = args->repeat;
      opt.plot = !args->no_plot;
      return pelton::run_study(args->file, opt);
    };
  });
}
