#include "src/campaign_slurm.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

namespace jamdem {

namespace fs = std::filesystem;

namespace {

// [D-]HH:MM:SS (or MM:SS) in seconds; -1 when it is not that.
long time_limit_seconds(const std::string& t) {
  static const std::regex form(R"(^(?:(\d+)-)?(?:(\d+):)?(\d+):(\d\d)$)");
  std::smatch m;
  if (!std::regex_match(t, m, form)) return -1;
  const long days = m[1].matched ? std::stol(m[1]) : 0, hours = m[2].matched ? std::stol(m[2]) : 0;
  return ((days * 24 + hours) * 60 + std::stol(m[3])) * 60 + std::stol(m[4]);
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((fs::path(d) / program).c_str(), X_OK) == 0) return true;
  return false;
}

// Single quotes for the shell.
std::string shell_quoted(const std::string& s) {
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

// Run a command, returning its exit status and its stdout.
std::pair<int, std::string> capture(const std::string& command) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, "could not start: " + command};
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace

void check_slurm_options(const SlurmOptions& o) {
  const long limit = time_limit_seconds(o.time);
  if (limit <= 0)
    throw CampaignError("--time '" + o.time + "': give the wall-time limit of one array task as HH:MM:SS or D-HH:MM:SS");
  if (o.margin_s > 0 && o.margin_s >= limit)
    throw CampaignError("--signal-margin " + std::to_string(o.margin_s) + " s is not shorter than --time " + o.time);
  if (!o.binary.empty() && !fs::exists(o.binary))
    throw CampaignError("--binary '" + o.binary + "' does not exist; nothing was written");
  if (o.submit && !on_path("sbatch"))
    throw CampaignError("--submit: sbatch is not on PATH, so this machine cannot submit to SLURM (on a cluster, "
                        "run this on a login node, after `module load slurm` where your site needs it); nothing "
                        "was written. Without --submit the array script is written for you to submit later");
}

std::string write_slurm_array(const Campaign& c, const SlurmOptions& o) {
  const long limit = time_limit_seconds(o.time);
  // Time to reach the next step boundary and write a checkpoint is seconds;
  // SLURM delivers the signal up to a minute late (it checks limits
  // periodically), so the margin leaves room for both.
  const long margin = o.margin_s > 0 ? o.margin_s : std::min(std::clamp(limit / 10, 60L, 600L), limit / 2);
  const fs::path self = fs::read_symlink("/proc/self/exe");
  // This binary by default: it runs on any x86-64 node, on the best ISA path
  // each node has (kernels/dispatch.hpp), unless built with JAMDEM_NATIVE.
  const fs::path binary = o.binary.empty() ? self : fs::path(o.binary);
  std::string warning;
#if defined(JAMDEM_NATIVE_BUILD)
  if (o.binary.empty())
    warning = "note: the array runs this binary, a JAMDEM_NATIVE build for this machine's CPU only (-march=native); "
              "a node without its instructions refuses to run it. For mixed nodes, build without JAMDEM_NATIVE\n";
#endif
  const fs::path dir = fs::absolute(c.dir).lexically_normal();
  std::error_code ec;
  fs::create_directories(dir / "slurm", ec);

  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# One array task per run of the campaign " << dir.string() << " (written by `jamdem campaign slurm`).\n"
    << "# Each task runs or resumes its run. SLURM signals it " << margin << " s before the limit; the run\n"
    << "# checkpoints, and the task requeues itself while its run is unfinished.\n"
    << "#SBATCH --job-name=jamdem-" << dir.filename().string() << "\n"
    << "#SBATCH --array=0-" << c.runs.size() - 1 << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << c.threads << "\n"
    << "#SBATCH --time=" << o.time << "\n"
    << "#SBATCH --signal=B:USR1@" << margin << "\n"
    << "#SBATCH --requeue\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --chdir=" << dir.string() << "\n"
    << "#SBATCH --output=" << (dir / "logs" / "slurm-%A_%a.out").string() << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.account.empty()) s << "#SBATCH --account=" << o.account << "\n";
  s << "\n"
    << "export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-" << c.threads << "}\n"
    << "jamdem=" << shell_quoted(binary.string()) << "\n"
    << "\"$jamdem\" campaign task " << shell_quoted(dir.string()) << " --index \"$SLURM_ARRAY_TASK_ID\" &\n"
    << "task=$!\n"
    << "trap 'kill -TERM \"$task\" 2>/dev/null' USR1 TERM\n"
    << "# wait returns early when a trapped signal arrives: wait on until the task has exited.\n"
    << "status=0\n"
    << "wait \"$task\" || status=$?\n"
    << "while kill -0 \"$task\" 2>/dev/null; do status=0; wait \"$task\" || status=$?; done\n"
    << "echo \"jamdem task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} (restart ${SLURM_RESTART_COUNT:-0}) exit $status\"\n"
    << "if [ \"$status\" -eq 3 ]; then  # stopped with a checkpoint: come back for the rest\n"
    << "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"\n"
    << "fi\n"
    << "exit \"$status\"\n";
  const fs::path script = dir / "slurm" / "array.sh";
  {
    std::ofstream out(script);
    out << s.str();
    if (!out) throw CampaignError("cannot write '" + script.string() + "'");
  }
  fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read, ec);

  std::string told = warning + "wrote " + script.string() + " (" + std::to_string(c.runs.size()) + " array tasks, " +
                     std::to_string(c.threads) + " cpus each, " + o.time + " per slot, checkpoint " +
                     std::to_string(margin) + " s before the limit)\n";
  if (!o.submit) return told + "submit it with: sbatch " + script.string() + "\n";
  const auto [status, output] = capture("sbatch --parsable " + shell_quoted(script.string()));
  if (status != 0) throw CampaignError("sbatch refused " + script.string() + ": " + output);
  const std::string job = output.substr(0, output.find_first_of(";\n"));
  std::ofstream(dir / "slurm" / "jobs.txt", std::ios::app) << job << "\n";
  return told + "submitted: job " + job + "\nwatch it with: jamdem campaign status " + dir.string() +
         "   (and squeue -j " + job + "); cancel with: scancel " + job + "\n";
}

std::map<std::size_t, SlurmTaskState> query_slurm(const Campaign& c) {
  std::map<std::size_t, SlurmTaskState> out;
  std::ifstream jobs(c.dir / "slurm" / "jobs.txt");
  std::string job, line;
  while (std::getline(jobs, line))
    if (!line.empty()) job = line;
  if (job.empty() || !on_path("squeue")) return out;
  // -r: one line per array task, pending ones too (else folded as J_[0-3]).
  const auto [status, text] =
      capture("squeue -h -r -j " + shell_quoted(job) + " -O JobArrayID:40,State:16,Reason:30,RestartCnt:8");
  if (status != 0) return out;
  std::stringstream lines(text);
  while (std::getline(lines, line)) {
    std::stringstream fields(line);
    std::string id, state, reason;
    std::int64_t restarts = 0;
    if (!(fields >> id >> state >> reason >> restarts)) continue;
    const auto underscore = id.find('_');
    if (underscore == std::string::npos || id.find('[') != std::string::npos) continue;
    const std::size_t index = std::stoul(id.substr(underscore + 1));
    out[index] = {reason == "None" ? state : state + " (" + reason + ")", restarts};
  }
  return out;
}

}  // namespace jamdem
