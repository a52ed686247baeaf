// Running a study: plan_study() looks at every run's folder and decides what to run, keep,
// continue or set aside; LocalExecutor runs the plan on this machine as child processes of
// `grainflow run`; submit_slurm() hands it to Slurm as two array jobs. Both keep the record
// study_runs.json; write_study_report() (study_report.cpp) turns the folders into tables.
#include "study_runner.hpp"

#include "case.hpp"
#include "input_error.hpp"
#include "output_file.hpp"
#include "run.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <utility>

namespace grainflow {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

/// The study's record of its runs (study_runs.json): status, exit code, wall time, and the
/// log's last lines of a run that failed. Kept across calls; written whole after each change.
class RunRecords {
 public:
  explicit RunRecords(fs::path file, bool writable = true) : file_(std::move(file)), writable_(writable) {
    if (fs::exists(file_)) {
      try {
        records_ = read_json_file(file_).value("runs", json::object());
      } catch (const std::exception&) {
        records_ = json::object();  // a damaged record is rebuilt from the runs' folders
      }
    }
  }
  void set(const std::string& run, const json& record) {
    records_[run] = record;
    save();
  }
  const json& all() const { return records_; }

 private:
  void save() const {
    if (!writable_) return;  // a dry run writes nothing
    write_file_atomically(file_, json{{"runs", records_}}.dump(2) + '\n');
  }
  fs::path file_;
  bool writable_ = true;
  json records_ = json::object();
};

/// The study's claim on its folder (study.lock, holding the process id) while it runs: a
/// second study into the same folder would take the first one's runs under way for killed
/// ones and set them aside. A lock whose process is gone is taken over.
class FolderLock {
 public:
  explicit FolderLock(fs::path file) : file_(std::move(file)) {
    for (int attempt = 0; attempt < 2; ++attempt) {
      const int fd = ::open(file_.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
      if (fd >= 0) {
        const std::string pid = std::to_string(getpid()) + "\n";
        const bool written = ::write(fd, pid.data(), pid.size()) == ssize_t(pid.size());
        close(fd);
        if (written) return;
        break;
      }
      if (const long holder = live_holder(file_))
        throw InputError(fmt::format("{}: expected no other grainflow study running into this folder, found process {} "
                                     "(wait for it, or stop it with Ctrl-C)",
                                     file_.parent_path().string(), holder));
      fs::remove(file_);  // its process is gone
    }
    throw InputError(fmt::format("{}: cannot be written ({})", file_.string(), std::strerror(errno)));
  }
  ~FolderLock() {
    std::error_code ignored;
    fs::remove(file_, ignored);
  }
  /// The process that holds the lock `file`, if it still runs (else 0).
  static long live_holder(const fs::path& file) {
    long holder = 0;
    std::ifstream(file) >> holder;
    return holder > 0 && kill(pid_t(holder), 0) == 0 ? holder : 0;
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  fs::path file_;
};

/// The last `lines` lines of a text file.
std::string tail_of(const fs::path& file, std::size_t lines) {
  std::ifstream in(file);
  std::vector<std::string> kept;
  for (std::string line; std::getline(in, line);) {
    kept.push_back(line);
    if (kept.size() > lines) kept.erase(kept.begin());
  }
  std::string text;
  for (const auto& l : kept) text += l + "\n";
  return text;
}

/// One run to launch: the study's run, and where it starts from.
struct Task {
  const StudyRun* run = nullptr;
  fs::path from;            ///< the checkpoint it starts from (empty: settle from the lattice)
  std::string depends_on;   ///< the stage that must be done first ("" none)
  /// A run continued in its own folder: the wall time its earlier parts took to reach `from`
  /// (wall_time_before()), so that its record gives the whole run's; nullopt where unknown.
  bool continues = false;
  std::optional<double> wall_time_before_s;
};

/// The seconds since 1970 of a time as run.json writes it (2026-12-22T13:22:59Z), if it is one.
std::optional<double> unix_time_of(const std::string& utc) {
  std::tm parts{};
  std::istringstream in(utc);
  in >> std::get_time(&parts, "%Y-%m-%dT%H:%M:%SZ");
  if (in.fail()) return std::nullopt;
  return double(timegm(&parts));
}

/// What a run continued in place from `from` has already cost: an interrupted run, its record's
/// wall time (which is the whole of it so far); a killed one, from the start its run.json gives
/// to the time `from` was written, plus, if that part itself continued the run, the earlier
/// parts its running record carries. Work after the checkpoint was lost and is not counted.
std::optional<double> wall_time_before(const fs::path& folder, RunState state, const json& record, const fs::path& from) {
  if (state == RunState::interrupted) {
    if (record.value("status", "") == "interrupted" && record.contains("wall_time_s") && record["wall_time_s"].is_number())
      return record["wall_time_s"].get<double>();
    return std::nullopt;
  }
  try {
    const json run_info = read_json_file(folder / "run.json").at("grainflow");
    const std::optional<double> started = unix_time_of(run_info.at("started_utc").get<std::string>());
    struct stat written {};
    if (!started || ::stat(from.c_str(), &written) != 0 || double(written.st_mtime) < *started) return std::nullopt;
    const double part = double(written.st_mtime) - *started;
    const json& began_from = run_info.at("from_checkpoint");
    const bool was_continued = began_from.is_string() && checkpoint_of_run_folder(began_from.get<std::string>(), folder);
    if (!was_continued) return part;
    if (record.contains("earlier_wall_time_s") && record["earlier_wall_time_s"].is_number())
      return part + record["earlier_wall_time_s"].get<double>();
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

struct Running {
  Task task;
  std::string command;  ///< as the record gives it
  Clock::time_point started;
};

/// A run's command line. On many ranks mpirun starts it (Open MPI's: it reads a Slurm
/// allocation's nodes inside an array task), unbound so that concurrent runs do not share
/// cores, as root only where it is told (--allow-run-as-root), and oversubscribed where a
/// local run asks more ranks times threads than the machine has cores.
std::vector<std::string> command_of(const Study& study, const Task& task, int threads, const fs::path& executable,
                                    StudyOptions::Executor executor) {
  std::vector<std::string> args;
  if (study.ranks_per_run > 1) {
    args = {"mpirun", "-np", std::to_string(study.ranks_per_run), "--bind-to", "none"};
    if (geteuid() == 0) args.push_back("--allow-run-as-root");
    if (executor == StudyOptions::Executor::local && threads * study.ranks_per_run > int(std::thread::hardware_concurrency()))
      args.push_back("--oversubscribe");
  }
  args.insert(args.end(), {executable.string(), "run", study.case_file.string(), "--out",
                           run_folder(study, *task.run).string()});
  for (const auto& o : task.run->overrides) args.insert(args.end(), {"--set", o});
  args.insert(args.end(), {"--set", fmt::format("run.threads={}", threads)});
  if (!task.from.empty()) args.insert(args.end(), {"--from", task.from.string()});
  return args;
}

std::string shell_text(const std::vector<std::string>& args) {
  std::string text;
  for (const auto& a : args) {
    const bool plain = a.find_first_of(" \"'[]{}$*?;&|<>()\\") == std::string::npos && !a.empty();
    std::string quoted = "'";
    for (char c : a) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    text += (text.empty() ? "" : " ") + (plain ? a : quoted + "'");
  }
  return text;
}

/// Starts `args` with its output to `log`; returns the child's pid.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(fmt::format("cannot start a run: fork failed ({})", std::strerror(errno)));
  if (pid == 0) {
    // A group of its own: a Ctrl-C at the terminal reaches the study alone, which passes one
    // interrupt on to each run (two would stop a run at once, off its exact continuation).
    setpgid(0, 0);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());  // mpirun from PATH; grainflow by its absolute path
    const std::string why = fmt::format("grainflow study: cannot start {}: {}\n", args[0], std::strerror(errno));
    if (::write(STDERR_FILENO, why.data(), why.size()) < 0) _exit(127);
    _exit(127);
  }
  return pid;
}

/// Moves a run's folder aside (OUT/superseded/NAME.K) so that two resolved cases never share
/// one folder and nothing is deleted.
void set_aside(const Study& study, const StudyRun& run, const std::string& why) {
  const fs::path folder = run_folder(study, run);
  const fs::path aside = study.output_directory / "superseded";
  fs::create_directories(aside);
  int k = 1;
  while (fs::exists(aside / fmt::format("{}.{}", run.name, k))) ++k;
  const fs::path target = aside / fmt::format("{}.{}", run.name, k);
  fs::rename(folder, target);
  std::cout << fmt::format("study: {} {}: moved to {}\n", run.name, why, target.string());
}

std::string duration_text(double seconds) {
  if (seconds < 90) return fmt::format("{:.0f}s", seconds);
  if (seconds < 5400) return fmt::format("{:.0f}m", seconds / 60);
  return fmt::format("{:.1f}h", seconds / 3600);
}

/// What is to be run, after looking at every run's folder.
struct Plan {
  std::vector<Task> tasks;                  ///< stages first
  std::map<std::string, bool> stage_ready;  ///< false until done
  std::size_t kept = 0, failed_before = 0, queued = 0;
};

/// What a shell command prints on its standard output, and its exit status (-1 if it could
/// not be started).
std::pair<int, std::string> output_of(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, ""};
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  return {pclose(pipe), output};
}

/// Whether Slurm still holds `job` (queued or running).
bool slurm_holds(const std::string& job) {
  return !output_of("squeue -h -j '" + job + "' 2>/dev/null").second.empty();
}

/// A finished run in another study's folder: what it ran, and the checkpoint it began from.
struct FinishedRun {
  fs::path folder;
  json relevant_case;      ///< results_relevant_case() of its run.json's case
  fs::path began_from;     ///< its run.json's from_checkpoint (empty: it began from the case)
  json record;             ///< that study's record of it (wall time, exit code), if any
};

std::vector<FinishedRun> finished_runs_in(const fs::path& source) {
  std::error_code ec;
  if (!fs::is_directory(source, ec))
    throw InputError(fmt::format("--reuse-from: expected a study's folder, found \"{}\" ({})", source.string(),
                                 fs::exists(source, ec) ? "not a folder" : "no such folder"));
  json records = json::object();
  try {
    if (fs::exists(source / "study_runs.json")) records = read_json_file(source / "study_runs.json").value("runs", json::object());
  } catch (const std::exception&) {  // the record is only for the wall times
  }
  std::vector<FinishedRun> finished;
  for (const auto& entry : fs::directory_iterator(source)) {
    const fs::path folder = entry.path();
    if (!entry.is_directory() || !fs::exists(folder / "run.json") || !fs::exists(folder / "summary.json")) continue;
    try {
      if (read_json_file(folder / "summary.json").value("status", "") != "done") continue;
      const json run_info = read_json_file(folder / "run.json");
      const json& began_from = run_info.at("grainflow").at("from_checkpoint");  // null: from the case
      finished.push_back({folder, results_relevant_case(run_info.at("case")),
                          began_from.is_string() ? fs::path(began_from.get<std::string>()) : fs::path(),
                          records.value(folder.filename().string(), json::object())});
    } catch (const std::exception&) {  // a folder that is not a finished run's
    }
  }
  std::sort(finished.begin(), finished.end(), [](const auto& a, const auto& b) { return a.folder < b.folder; });
  return finished;
}

bool same_bytes(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::file_size(a, ec) != fs::file_size(b, ec) || ec) return false;
  std::ifstream in_a(a, std::ios::binary), in_b(b, std::ios::binary);
  return std::equal(std::istreambuf_iterator<char>(in_a), {}, std::istreambuf_iterator<char>(in_b), {});
}

/// --reuse-from: each stage and run of this study that has nothing in its folder yet takes a
/// finished run of another study whose resolved case is the same (what does not change the
/// results aside, as for keeping a run), by copying its folder. A run that branches from a
/// stage is taken only if the checkpoint it began from holds the same bytes as this study's
/// stage's settled.chk (its own, or the one it takes): the same case on another settled bed
/// is another run. A run that was continued from a checkpoint of its own is not taken, since
/// where it first began can no longer be checked.
std::map<std::string, fs::path> reuse_finished_runs(const Study& study, const std::vector<FinishedRun>& finished,
                                                    bool dry_run, RunRecords& records) {
  std::map<std::string, fs::path> taken;  // a run's name -> the folder it was taken from
  if (finished.empty()) return taken;
  std::map<std::string, fs::path> settled_bed;  // a stage's name -> the settled.chk its runs begin from
  const auto match = [&](const StudyRun& run) -> const FinishedRun* {
    const json wanted = results_relevant_case(run.resolved_case);
    for (const FinishedRun& f : finished) {
      if (f.relevant_case != wanted) continue;
      if (run.stage.empty() ? f.began_from.empty()
                            : settled_bed.count(run.stage) && !f.began_from.empty() && fs::exists(f.began_from) &&
                                  same_bytes(f.began_from, settled_bed[run.stage]))
        return &f;
    }
    return nullptr;
  };
  const auto take = [&](const StudyRun& run, const FinishedRun& from) {
    taken[run.name] = from.folder;
    if (dry_run) return;  // the plan lists it
    std::cout << fmt::format("study: {} taken from {}\n", run.name, from.folder.string());
    fs::copy(from.folder, run_folder(study, run), fs::copy_options::recursive);
    json record = from.record;
    record["status"] = "done";
    record["taken_from"] = from.folder.string();
    records.set(run.name, record);
  };
  for (const StudyRun& stage : study.stages) {
    const RunState state = run_state(study, stage);
    if (state == RunState::done) settled_bed[stage.name] = run_folder(study, stage) / "settled.chk";
    if (state != RunState::pending) continue;
    if (const FinishedRun* from = match(stage)) {
      take(stage, *from);
      settled_bed[stage.name] = from->folder / "settled.chk";
    }
  }
  for (const StudyRun& run : study.runs)
    if (run_state(study, run) == RunState::pending)
      if (const FinishedRun* from = match(run)) take(run, *from);
  return taken;
}

/// `taken`: the runs that --reuse-from copies in (in a dry run, would copy in).
Plan plan_study(const Study& study, const StudyOptions& options, int threads, const RunRecords& records,
                const std::map<std::string, fs::path>& taken) {
  Plan plan;
  std::set<std::string> stages_to_run;
  const auto plan_one = [&](const StudyRun& run, bool is_stage) {
    RunState state = run_state(study, run);
    // A stage run again makes every run that branches from it stale.
    const bool stage_rerun = !run.stage.empty() && stages_to_run.count(run.stage) > 0;
    if (stage_rerun && state != RunState::pending) state = RunState::changed;
    Task task;
    task.run = &run;
    task.depends_on = run.stage;
    if (is_stage) plan.stage_ready[run.name] = false;
    if (!run.stage.empty()) task.from = study.output_directory / run.stage / "settled.chk";
    const auto line = [&](const std::string& what) {
      if (options.dry_run)
        std::cout << fmt::format("{:<40} {:<12} {}\n", run.name, run_state_name(state), what);
    };
    if (const auto from = taken.find(run.name); from != taken.end()) {
      if (is_stage) plan.stage_ready[run.name] = true;
      ++plan.kept;
      if (options.dry_run)
        std::cout << fmt::format("{:<40} {:<12} from {}\n", run.name, "taken", from->second.string());
      return;
    }
    // A run that a Slurm job of this study still holds is left to it.
    const json record = records.all().value(run.name, json::object());
    if (record.value("status", "") == "submitted" && slurm_holds(record.value("slurm_job", ""))) {
      ++plan.queued;
      line("queued in Slurm job " + record.value("slurm_job", ""));
      return;
    }
    switch (state) {
      case RunState::done:
        if (is_stage) plan.stage_ready[run.name] = true;
        ++plan.kept;
        line("kept");
        return;
      case RunState::failed:
        if (!options.rerun_failed) {
          ++plan.failed_before;
          line("kept (--rerun-failed runs it again)");
          return;
        }
        break;
      case RunState::interrupted:
      case RunState::killed:
        task.from = state == RunState::interrupted ? run_folder(study, run) / "interrupted.chk"
                                                   : newest_periodic_checkpoint(run_folder(study, run));
        task.depends_on.clear();
        task.continues = true;
        task.wall_time_before_s = wall_time_before(run_folder(study, run), state, record, task.from);
        break;
      default:
        break;
    }
    if (is_stage) stages_to_run.insert(run.name);
    line(shell_text(command_of(study, task, threads, options.executable, options.executor)));
    if (!options.dry_run && (state == RunState::changed || state == RunState::incomplete ||
                             state == RunState::failed))
      set_aside(study, run,
                state != RunState::changed ? run_state_name(state)
                : stage_rerun              ? "branched from a stage that is run again"
                                           : "holds a run of another case");
    plan.tasks.push_back(task);
  };
  for (const StudyRun& stage : study.stages) plan_one(stage, true);
  for (const StudyRun& run : study.runs) plan_one(run, false);
  return plan;
}

/// The local executor: `jobs` runs at once, stages first, as child processes of this one.
class LocalExecutor {
 public:
  LocalExecutor(const Study& study, Plan& plan, const StudyOptions& options, int threads, int jobs,
                RunRecords& records)
      : study_(study), plan_(plan), options_(options), threads_(threads), jobs_(jobs), records_(records),
        launched_(plan.tasks.size(), false) {
    // The ETA's wall times: the variants' runs (not the stages) of this call, and until one of
    // them ends, those of the runs that the study's record says were done before.
    for (const auto& [name, record] : records.all().items())
      if (!plan.stage_ready.count(name) && record.value("status", "") == "done" && record.contains("wall_time_s") &&
          record["wall_time_s"].is_number())
        earlier_wall_times_.push_back(record["wall_time_s"].get<double>());
  }

  int run() {
    install_interrupt_handler();
    bool ended_one = false;
    while (true) {
      if (interrupt_requested() && !stopping_) {
        stopping_ = true;
        std::cout << "study: interrupted; stopping every run (each writes its interrupted.chk)\n";
        for (const auto& [pid, r] : running_) kill(pid, SIGINT);
      }
      launch_ready();
      progress(ended_one);
      ended_one = false;
      if (running_.empty()) break;
      int status = 0;
      const pid_t pid = waitpid(-1, &status, WNOHANG);
      if (pid <= 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        continue;
      }
      ended_one = finish(pid, status);
    }
    write_study_report(study_);
    return stopping_ ? exit_interrupted : conclude();
  }

 private:
  /// Launches what is ready, in order, up to the number of jobs.
  void launch_ready() {
    for (std::size_t k = 0; !stopping_ && k < plan_.tasks.size() && int(running_.size()) < jobs_; ++k) {
      if (launched_[k]) continue;
      const Task& task = plan_.tasks[k];
      if (!task.depends_on.empty() && !plan_.stage_ready[task.depends_on]) continue;
      launched_[k] = true;
      const auto args = command_of(study_, task, threads_, options_.executable, StudyOptions::Executor::local);
      const pid_t pid = spawn(args, study_.output_directory / "logs" / (task.run->name + ".log"));
      running_[pid] = Running{task, shell_text(args), Clock::now()};
      json record = {{"status", "running"}, {"command", running_[pid].command}};
      if (task.wall_time_before_s) record["earlier_wall_time_s"] = *task.wall_time_before_s;  // if this part is killed too
      records_.set(task.run->name, record);
    }
  }

  /// Says where the study stands: at once where `now`, else at most every 10 s.
  void progress(bool now) {
    if (!now && Clock::now() - last_progress_ < std::chrono::seconds(10)) return;
    last_progress_ = Clock::now();
    const std::size_t total = plan_.tasks.size(), before = plan_.kept + plan_.failed_before;
    const std::size_t waiting = total - done_ - failed_ - running_.size();
    std::string eta;
    if (const auto& times = wall_times_.empty() ? earlier_wall_times_ : wall_times_; !times.empty()) {
      double mean = 0;
      for (double w : times) mean += w / double(times.size());
      eta = fmt::format("; ETA {}", duration_text(mean * double(waiting + running_.size()) / double(jobs_)));
    }
    std::cout << fmt::format("study: {} of {} done ({} by this call), {} running, {} failed, {} waiting{}\n",
                             plan_.kept + done_, before + total, done_, running_.size(),
                             plan_.failed_before + failed_, waiting, eta)
              << std::flush;
  }

  /// Records the run that process `pid` ran, ended with `status`; false if it was not ours.
  bool finish(pid_t pid, int status) {
    const auto it = running_.find(pid);
    if (it == running_.end()) return false;
    const Running r = it->second;
    running_.erase(it);
    const double wall = std::chrono::duration<double>(Clock::now() - r.started).count();
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const StudyRun& run = *r.task.run;
    const fs::path log = study_.output_directory / "logs" / (run.name + ".log");
    // A continued run's record gives the whole run's wall time, or none where its earlier
    // parts' are unknown (this part's then apart).
    json record = {{"exit_code", code}, {"command", r.command}};
    set_wall_time(record, wall, r.task.continues ? r.task.from.string() : std::string(),
                  r.task.wall_time_before_s ? json(*r.task.wall_time_before_s) : json());
    const bool stage = plan_.stage_ready.count(run.name) > 0;
    if (code == exit_ok) {
      record["status"] = "done";
      ++done_;
      if (!stage && record["wall_time_s"].is_number())  // the ETA's: the variants' runs
        wall_times_.push_back(record["wall_time_s"].get<double>());
      if (stage) plan_.stage_ready[run.name] = true;
    } else {
      record["status"] = code == exit_interrupted ? "interrupted" : code == exit_input ? "bad input" : "failed";
      record["log_tail"] = tail_of(log, 12);
      if (code != exit_interrupted) {
        ++failed_;
        std::cout << fmt::format("study: {} {} (exit {}); its log: {}\n", run.name, record["status"].get<std::string>(),
                                 code, log.string());
      }
    }
    records_.set(run.name, record);
    return true;
  }

  /// The closing lines and the exit code once every run has ended.
  int conclude() const {
    // A stage that failed leaves its runs unlaunched: they count as failed.
    std::size_t blocked = 0;
    for (bool launched : launched_) blocked += !launched;
    if (blocked > 0) std::cout << fmt::format("study: {} run(s) not started: their stage failed\n", blocked);
    const std::size_t failed = failed_ + plan_.failed_before + blocked;
    std::cout << fmt::format("study: {} run(s) done now, {} kept from before, {} failed; {} and {}\n", done_, plan_.kept,
                             failed, (study_.output_directory / "study.csv").string(),
                             (study_.output_directory / "study.md").string());
    return failed > 0 ? exit_failed : exit_ok;
  }

  const Study& study_;
  Plan& plan_;
  const StudyOptions& options_;
  const int threads_, jobs_;
  RunRecords& records_;
  std::map<pid_t, Running> running_;
  std::vector<bool> launched_;
  std::size_t done_ = 0, failed_ = 0;
  std::vector<double> wall_times_, earlier_wall_times_;
  Clock::time_point last_progress_ = Clock::now();
  bool stopping_ = false;
};

/// The script of every array task: it runs line SLURM_ARRAY_TASK_ID + 1 of its task list
/// ("NAME<tab>COMMAND") and records the run's exit code and wall time in
/// slurm/records/NAME.json. It ignores SIGTERM itself (a time limit's or scancel's), so that
/// it outlives the run, which stops with its interrupted.chk.
constexpr const char* kArrayScript = R"sh(#!/bin/bash
# Written by grainflow study --executor slurm: one array task, one run.
trap '' TERM INT
list="$1"
records="$2"
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$list")
name=${line%%$'\t'*}
command=${line#*$'\t'}
start=$(date +%s.%N)
eval "$command"
code=$?
end=$(date +%s.%N)
case $code in 0) status=done ;; 130) status=interrupted ;; 2) status="bad input" ;; *) status=failed ;; esac
printf '{"status": "%s", "exit_code": %d, "wall_time_s": %s, "slurm_job": "%s_%s"}\n' "$status" "$code" \
  "$(awk "BEGIN {print $end - $start}")" "$SLURM_ARRAY_JOB_ID" "$SLURM_ARRAY_TASK_ID" > "$records/$name.json"
exit $code
)sh";

/// Submits one array job of `tasks`; returns its job id.
std::string submit_array(const Study& study, const std::vector<const Task*>& tasks, const std::string& label,
                         const std::string& dependency, const StudyOptions& options, int threads, int jobs) {
  const fs::path folder = fs::absolute(study.output_directory / "slurm");
  const fs::path list = folder / (label + ".tasks");
  std::string lines;
  for (const Task* task : tasks)
    lines += task->run->name + '\t' + shell_text(command_of(study, *task, threads, options.executable, StudyOptions::Executor::slurm)) + " > " +
             shell_text({fs::absolute(study.output_directory / "logs" / (task->run->name + ".log")).string()}) +
             " 2>&1\n";
  write_file_atomically(list, lines);
  std::vector<std::string> sbatch = {"sbatch", "--parsable", fmt::format("--array=0-{}%{}", tasks.size() - 1, jobs),
                                     fmt::format("--ntasks={}", study.ranks_per_run),
                                     fmt::format("--cpus-per-task={}", threads),
                                     "--job-name=grainflow-" + study.file.stem().string() + "-" + label,
                                     "--output=" + (folder / (label + "_%A_%a.out")).string()};
  if (!study.slurm_partition.empty()) sbatch.push_back("--partition=" + study.slurm_partition);
  if (!study.slurm_time_limit.empty()) sbatch.push_back("--time=" + study.slurm_time_limit);
  if (!dependency.empty()) sbatch.push_back("--dependency=afterok:" + dependency);
  for (const auto& a : study.slurm_arguments) sbatch.push_back(a);
  sbatch.insert(sbatch.end(), {(folder / "array_task.sh").string(), list.string(), (folder / "records").string()});
  auto [status, output] = output_of(shell_text(sbatch) + " 2>&1");
  if (status == -1) throw std::runtime_error("cannot run sbatch");
  while (!output.empty() && std::isspace(static_cast<unsigned char>(output.back()))) output.pop_back();
  if (status != 0 || output.empty() || output.find_first_not_of("0123456789;") != std::string::npos)
    throw InputError(fmt::format("{}: sbatch refused the {} array: {}", study.file.string(), label, output));
  return output.substr(0, output.find(';'));  // "JOBID" or "JOBID;CLUSTER"
}

/// The Slurm executor: the stages as one array job, the runs as another depending on it.
int submit_slurm(const Study& study, const Plan& plan, const StudyOptions& options, int threads, int jobs,
                 RunRecords& records) {
  const fs::path folder = study.output_directory / "slurm";
  fs::create_directories(folder / "records");
  write_file_atomically(folder / "array_task.sh", kArrayScript);
  fs::permissions(folder / "array_task.sh", fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
  std::vector<const Task*> stages, runs;
  for (const Task& task : plan.tasks) (plan.stage_ready.count(task.run->name) ? stages : runs).push_back(&task);
  std::string stage_job;
  const auto record_submitted = [&](const std::vector<const Task*>& tasks, const std::string& job) {
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      fs::remove(folder / "records" / (tasks[k]->run->name + ".json"));
      json record = {{"status", "submitted"}, {"slurm_job", fmt::format("{}_{}", job, k)}};
      if (tasks[k]->continues) {  // the report adds what its earlier parts took (write_study_report())
        record["continued_from"] = tasks[k]->from.string();
        record["earlier_wall_time_s"] = tasks[k]->wall_time_before_s ? json(*tasks[k]->wall_time_before_s) : json();
      }
      records.set(tasks[k]->run->name, record);
    }
  };
  if (!stages.empty()) {
    stage_job = submit_array(study, stages, "stages", "", options, threads, jobs);
    record_submitted(stages, stage_job);
  }
  std::string run_job;
  if (!runs.empty()) {
    run_job = submit_array(study, runs, "runs", stage_job, options, threads, jobs);
    record_submitted(runs, run_job);
  }
  std::cout << fmt::format("study: {} stage(s){} and {} run(s){} submitted, {} kept, {} failed kept, {} still queued; "
                           "once they are done: grainflow study {} --report\n",
                           stages.size(), stage_job.empty() ? "" : " (job " + stage_job + ")", runs.size(),
                           run_job.empty() ? "" : " (job " + run_job + ")", plan.kept, plan.failed_before, plan.queued,
                           study.file.string());
  return exit_ok;
}

}  // namespace

int run_study(const Study& study, const StudyOptions& options) {
  const int threads = options.threads.value_or(study.threads_per_run);
  const int cores = std::max(1, int(std::thread::hardware_concurrency()));
  const int cores_per_run = threads * study.ranks_per_run;
  const int jobs = std::max(1, options.jobs.value_or(study.jobs > 0 ? study.jobs : cores / cores_per_run));
  if (options.report_only) {
    write_study_report(study);
    return exit_ok;
  }
  std::vector<FinishedRun> finished;  // read (and a bad --reuse-from refused) before anything is written
  for (const fs::path& source : options.reuse_from)
    for (FinishedRun& run : finished_runs_in(source)) finished.push_back(std::move(run));
  if (options.dry_run)
    std::cout << fmt::format("study {}: {} stage(s), {} run(s) into {}, {} at once with {} thread(s){} each{}\n",
                             study.file.string(), study.stages.size(), study.runs.size(),
                             study.output_directory.string(), jobs, threads,
                             study.ranks_per_run > 1 ? fmt::format(" on {} ranks", study.ranks_per_run) : "",
                             options.executor == StudyOptions::Executor::slurm ? ", as Slurm array jobs" : "");
  std::optional<FolderLock> lock;
  if (options.dry_run) {
    if (const long holder = FolderLock::live_holder(study.output_directory / "study.lock"))
      std::cout << fmt::format("study: process {} is running this folder's study: the runs it has under way show as "
                               "killed or incomplete\n",
                               holder);
  } else {
    fs::create_directories(study.output_directory / "logs");
    lock.emplace(study.output_directory / "study.lock");
  }
  RunRecords records(study.output_directory / "study_runs.json", !options.dry_run);
  const std::map<std::string, fs::path> taken = reuse_finished_runs(study, finished, options.dry_run, records);
  Plan plan = plan_study(study, options, threads, records, taken);
  if (options.dry_run) return exit_ok;
  if (options.executor == StudyOptions::Executor::slurm) return submit_slurm(study, plan, options, threads, jobs, records);
  return LocalExecutor(study, plan, options, threads, jobs, records).run();
}

}  // namespace grainflow
