// jamdem: the command line.
#include <omp.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "src/analysis.hpp"
#include "src/bench.hpp"
#include "src/campaign_cli.hpp"
#include "src/profile.hpp"
#include "src/run.hpp"
#include "src/status.hpp"

namespace fs = std::filesystem;

namespace {

// The default profile: profiles/demo.toml here, or in the source tree.
std::string default_profile() {
  const fs::path local = "profiles/demo.toml";
  if (fs::exists(local)) return local.string();
  return (fs::path(JAMDEM_SOURCE_DIR) / local).string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"jamdem: slow isotropic compression of frictionless soft spheres"};
  app.require_subcommand(1);

  std::string profile_path, out;
  std::vector<std::string> overrides;
  int threads = 0;
  bool overwrite = false;
  CLI::App* run = app.add_subcommand("run", "run a campaign from a profile");
  run->add_option("profile", profile_path, "profile (TOML); default profiles/demo.toml");
  run->add_option("--out", out, "run directory; default runs/<profile name>");
  run->add_option("--threads", threads,
                  "OpenMP threads (default: OMP_NUM_THREADS, else all cores, fewer while other jobs take cores)")
      ->check(CLI::PositiveNumber);
  run->add_option("--set", overrides, "override a profile key, e.g. --set scene.particles=500")
      ->take_all();
  run->add_flag("--overwrite", overwrite, "replace the output of an existing run directory");
  std::string from;
  run->add_option("--from", from,
                  "start from another run's state: RUN (its newest checkpoint), RUN:step=S, RUN:snapshot=K or RUN:phi=X (the nearest snapshot); "
                  "without a profile, RUN's own profile (with --set)");

  std::string run_dir;
  CLI::App* resume = app.add_subcommand("resume", "continue a stopped run from its newest intact checkpoint");
  resume->add_option("run", run_dir, "run directory")->required();
  resume->add_option("--threads", threads, "OpenMP threads (any number: the answers do not change)")
      ->check(CLI::PositiveNumber);
  std::optional<double> skin;
  resume->add_option("--skin", skin,
                     "neighbour skin for this sitting, in <d> (the answers do not change; default: the profile's)");

  CLI::App* status = app.add_subcommand("status", "show where a run stands");
  status->add_option("run", run_dir, "run directory")->required();

  jamdem::BenchOptions bench_options;
  std::string state_file;
  CLI::App* bench = app.add_subcommand("bench", "time a production-like stretch of a campaign");
  bench->add_option("profile", profile_path, "profile (TOML); default profiles/demo.toml");
  bench->add_option("--threads", threads, "OpenMP threads")->check(CLI::PositiveNumber);
  bench->add_option("--set", overrides, "override a profile key")->take_all();
  bench->add_option("--phi", bench_options.phi, "volume fraction of the prepared state (default 0.66)");
  bench->add_option("--steps", bench_options.steps, "steps per repetition (default 20000)");
  bench->add_option("--repeat", bench_options.repeat, "repetitions; the median is reported (default 3)");
  bench->add_option("--state", state_file, "prepared state file (written if missing)");
  bench->add_flag("--campaign", bench_options.campaign,
                  "time the campaign's own start: its preparation, then --warmup steps at its rate, rattlers and all");
  bench->add_option("--warmup", bench_options.campaign_warmup,
                    "with --campaign: steps of the compression before the timed ones (default 100000)")
      ->check(CLI::NonNegativeNumber);
  std::string keep;
  bench->add_option("--keep", keep, "keep the last repetition's run directory (series.h5) here");
  bench->add_flag("--phases", bench_options.phases,
                  "time every pass of every step on every thread and print them (neighbours, forces, integration, "
                  "waiting; output and checkpoints)");

  std::vector<std::string> runs;
  CLI::App* analyze = app.add_subcommand("analyze", "jamming, state line, K baseline and events of runs");
  analyze->add_option("runs", runs, "run directories")->required();

  CLI::App* keys = app.add_subcommand("keys", "print every profile key as a Markdown table");

  std::string source, lammps_file;
  CLI::App* exporter = app.add_subcommand("export", "write a run's state as a LAMMPS data file (atom_style sphere)");
  exporter->add_option("run", source, "RUN (its newest checkpoint), RUN:step=S, or a checkpoint file")->required();
  exporter->add_option("--lammps", lammps_file, "the data file to write")->required();

  CLI::App* importer = app.add_subcommand("import", "a LAMMPS data file (atom_style sphere) as a state to run --from");
  importer->add_option("data", lammps_file, "LAMMPS data file")->required();
  importer->add_option("--out", out, "the run directory to create (then: jamdem run --from it)")->required();
  importer->add_option("--profile", profile_path, "profile whose scene the atoms are (default: one made from the file)");
  importer->add_option("--set", overrides, "override a profile key")->take_all();

  jamdem::CampaignCommands campaign(app);

  CLI11_PARSE(app, argc, argv);
  try {
    if (campaign.chosen()) return campaign.run();
    if (*keys) {
      std::cout << jamdem::profile_reference() << "\n" << jamdem::leg_reference();
      return 0;
    }
    if (*analyze) {
      for (const std::string& r : runs) std::cout << jamdem::analyze_run(r) << '\n';
      return 0;
    }
    if (*exporter) {
      jamdem::export_lammps(jamdem::parse_branch_point(source), lammps_file);
      return 0;
    }
    if (*importer) {
      jamdem::import_lammps(lammps_file, profile_path, overrides, out);
      return 0;
    }
    if (*status) {
      std::cout << jamdem::describe_run(run_dir);
      return 0;
    }
    if (threads > 0) omp_set_num_threads(threads);
    // Without a fixed thread count the run adapts it to a shared machine.
    const jamdem::RunOptions options{threads == 0 && std::getenv("OMP_NUM_THREADS") == nullptr};
    if (*resume) {
      jamdem::resume_run(run_dir, options, skin);
      return 0;
    }
    if (!from.empty()) {
      const jamdem::BranchPoint at = jamdem::parse_branch_point(from);
      const jamdem::Profile profile =
          profile_path.empty()
              ? jamdem::parse_profile(jamdem::inherited_profile_text(at), (at.run / "profile.toml").string(), overrides)
              : jamdem::load_profile(profile_path, overrides);
      jamdem::Branch branch = jamdem::load_branch(at, profile);
      if (out.empty())
        out = (fs::path("runs") / (profile_path.empty() ? at.run.filename().string() + "-branch-" +
                                                             std::to_string(branch.step)
                                                       : fs::path(profile_path).stem().string()))
                  .string();
      jamdem::start_branch(profile, std::move(branch), out, overwrite, options);
      return 0;
    }
    if (profile_path.empty()) profile_path = default_profile();
    const jamdem::Profile profile = jamdem::load_profile(profile_path, overrides);
    if (*bench) {
      bench_options.state = state_file;
      bench_options.keep = keep;
      jamdem::run_bench(profile, bench_options);
      return 0;
    }
    if (out.empty()) out = (fs::path("runs") / fs::path(profile_path).stem()).string();
    jamdem::start_run(profile, out, overwrite, options);
  } catch (const std::exception& e) {
    std::cerr << "jamdem: error: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
