// bubbly study: the points of a study run as child processes, each an ordinary `bubbly run` of
// this executable into its own folder (docs/study.md). A process per point rather than a thread
// because a run is not made to share a process: the serial HDF5 library is not thread-safe, each
// run sets its own OpenMP threads, and a point that crashes or must be stopped at its time-out
// takes nothing else down with it. The run also writes exactly the folder `bubbly run` would,
// so one point is repeated by hand with the command in its command.txt.
#include "app/study.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>
#include <thread>

#include "app/study_comm.hpp"
#include "framework/errors.hpp"
#include "framework/log.hpp"
#include "framework/output.hpp"
#include "framework/study.hpp"

namespace bubbly {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Starts `args` with stdout and stderr to `log`; the child dies with this process, so an
/// interrupted study leaves no runs behind to race the resumed one.
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::system_error(errno, std::generic_category(), "fork");
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    const int out = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = open("/dev/null", O_RDONLY);
    if (out < 0 || in < 0) _exit(127);
    dup2(in, 0);
    dup2(out, 1);
    dup2(out, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string last_line(const fs::path& path) {
  std::istringstream in(read_text(path));
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last;
}

std::string shell_quoted(const std::string& s) {
  if (s.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=+,:@") ==
      std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

int default_jobs() {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, cores / launcher_local_ranks());
}

struct Child {
  std::size_t point;
  pid_t pid;
  Clock::time_point start;
  int slots;
};

class PointRunner {
 public:
  PointRunner(const Study& study, fs::path out, int jobs, const Log& log, std::string tag)
      : study_(study), out_(std::move(out)), jobs_(jobs), log_(log), tag_(std::move(tag)) {
    exe_ = fs::read_symlink("/proc/self/exe").string();
  }

  std::map<std::size_t, PointResult> run(const std::vector<std::size_t>& mine) {
    std::deque<std::size_t> queue;
    for (std::size_t i : mine) {
      if (auto r = finished_point(study_.points[i], dir(i).string())) {
        log_.info("{}point {} {}: finished earlier, not run again", tag_, study_.points[i].id,
                  r->status);
        results_[i] = *r;
      } else {
        queue.push_back(i);
      }
    }
    total_ = queue.size();
    while (!queue.empty() || !running_.empty()) {
      // A point takes as many of the jobs as it has threads; one alone always starts.
      while (!queue.empty()) {
        const int slots = std::clamp(study_.points[queue.front()].threads, 1, jobs_);
        if (!running_.empty() && used_ + slots > jobs_) break;
        start(queue.front(), slots);
        queue.pop_front();
      }
      if (!reap()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return results_;
  }

 private:
  fs::path dir(std::size_t i) const { return out_ / study_.points[i].dir; }

  void start(std::size_t i, int slots) {
    const StudyPoint& p = study_.points[i];
    const fs::path d = dir(i);
    fs::create_directories(d);
    // What an earlier, different run left here must not pass for this one's result.
    for (const char* f : {"summary.json", "point.json"}) fs::remove(d / f);
    write_file_atomically((d / "scene.toml").string(), p.scene_text);
    std::vector<std::string> args = {exe_, "run", study_.scene_file};
    for (const auto& o : p.overrides) args.insert(args.end(), {"--set", o});
    args.insert(args.end(), {"-q", "-o", d.string()});
    std::string command = "bubbly";
    for (std::size_t k = 1; k < args.size(); ++k) {
      command += ' ';
      command += shell_quoted(args[k]);
    }
    write_file_atomically((d / "command.txt").string(), command + "\n");
    running_.push_back({i, spawn(args, (d / "run.log").string()), Clock::now(), slots});
    used_ += slots;
  }

  /// Collects every run that has ended (or outlived the time-out); whether any did.
  bool reap() {
    bool any = false;
    for (auto it = running_.begin(); it != running_.end();) {
      int status = 0;
      const pid_t w = waitpid(it->pid, &status, WNOHANG);
      if (w < 0) throw std::system_error(errno, std::generic_category(), "waitpid");
      const double elapsed = seconds_since(it->start);
      bool timed_out = false;
      if (w == 0) {
        if (study_.point_timeout <= 0 || elapsed <= study_.point_timeout) {
          ++it;
          continue;
        }
        kill(it->pid, SIGKILL);
        waitpid(it->pid, &status, 0);
        timed_out = true;
      }
      finish(it->point, status, timed_out, elapsed);
      used_ -= it->slots;
      it = running_.erase(it);
      any = true;
    }
    return any;
  }

  void finish(std::size_t i, int status, bool timed_out, double elapsed) {
    const StudyPoint& p = study_.points[i];
    const fs::path d = dir(i);
    std::string abnormal;
    bool interrupted = false;
    if (timed_out) {
      abnormal = fmt::format("stopped at the point_timeout of {:g} s", study_.point_timeout);
    } else if (WIFSIGNALED(status)) {
      const int sig = WTERMSIG(status);
      interrupted = sig == SIGINT || sig == SIGTERM || sig == SIGHUP;
      abnormal = fmt::format("killed by signal {} ({})", sig, strsignal(sig));
    } else {
      const int code = WEXITSTATUS(status);
      if (!((code == exit_ok || code == exit_run_failed) && fs::exists(d / "summary.json"))) {
        const std::string line = last_line(d / "run.log");
        abnormal = fmt::format("exit code {}{}", code, line.empty() ? "" : ": " + line);
      }
    }
    PointResult r;
    if (interrupted) {
      // Not recorded: the run did not end by itself, so a resumed study runs it again.
      r.failure = abnormal + "; not recorded, a resumed study runs it again";
      r.wall_seconds = elapsed;
    } else {
      r = record_point(d.string(), elapsed, abnormal);
    }
    ++done_;
    if (r.ok())
      log_.info("{}point {} ok, {:.2f} s, {} steps [{}/{}]", tag_, p.id, r.wall_seconds, r.steps,
                done_, total_);
    else
      log_.info("{}point {} failed: {} [{}/{}]", tag_, p.id, r.failure, done_, total_);
    results_[i] = r;
  }

  const Study& study_;
  fs::path out_;
  int jobs_;
  const Log& log_;
  std::string tag_, exe_;
  std::vector<Child> running_;
  int used_ = 0;
  std::size_t done_ = 0, total_ = 0;
  std::map<std::size_t, PointResult> results_;
};

/// Draws study.png with scripts/plot_study.py where Debian's python3 is, else says how.
void plot(const fs::path& csv, const Log& log) {
  const std::string script = std::string(BUBBLY_SOURCE_DIR) + "/scripts/plot_study.py";
  const std::string python = "/usr/bin/python3";
  const fs::path png = csv.parent_path() / "study.png";
  const std::string by_hand =
      fmt::format("python3 {} {} -o {}", script, csv.string(), png.string());
  if (access(python.c_str(), X_OK) != 0 || !fs::exists(script)) {
    log.info("study: no {} or no {}; draw the plot with: {}", python, script, by_hand);
    return;
  }
  const pid_t pid = spawn({python, script, csv.string(), "-o", png.string()},
                          (csv.parent_path() / "plot.log").string());
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
    log.info("study: plot {}", png.string());
  else
    log.warn("the plot failed (see {}); draw it with: {}",
             (csv.parent_path() / "plot.log").string(), by_hand);
}

int run_ranks(const StudyOptions& o, Communicator& comm) {
  const bool root = comm.rank() == 0;
  const Log log(o.quiet ? Log::Level::warning : Log::Level::info);
  const Study study = Study::load(o.file, builtin_registry());
  const fs::path out = o.out_dir.empty() ? fs::path("out") / study.name : fs::path(o.out_dir);
  const int jobs = o.jobs > 0 ? o.jobs : default_jobs();
  const auto start = Clock::now();
  if (root) {
    fs::create_directories(out);
    write_file_atomically((out / "study.toml").string(), read_text(o.file));
    const StudyPoint& ref = study.points[study.reference];
    log.info("study {}: {} points{}, reference {} ({}), {} rank{} x {} job{} -> {}", study.name,
             study.points.size() - (study.named_reference ? 1 : 0),
             study.duplicates ? fmt::format(" ({} duplicates dropped)", study.duplicates) : "",
             ref.id, study.named_reference ? "named" : "finest", comm.size(),
             comm.size() > 1 ? "s" : "", jobs, jobs > 1 ? "s" : "", out.string());
  }
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < study.points.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(comm.size())) == comm.rank())
      mine.push_back(i);
  const std::string tag = comm.size() > 1 ? fmt::format("[rank {}] ", comm.rank()) : "";
  std::map<std::size_t, PointResult> results = PointRunner(study, out, jobs, log, tag).run(mine);

  // The rank that ran the reference sends its profiles, so no rank needs another's files.
  const int owner = static_cast<int>(study.reference % static_cast<std::size_t>(comm.size()));
  std::string payload;
  if (comm.rank() == owner)
    payload = to_json(reference_profiles(study, out.string(), results.at(study.reference)));
  comm.broadcast(payload, owner);
  const std::vector<Profile> reference = profiles_from_json(payload);

  std::string rows_text;
  for (const auto& [i, r] : results)
    rows_text += to_json(study_row(study, i, r, out.string(), reference)) + "\n";
  const std::vector<std::string> gathered = comm.gather(rows_text);

  int code = exit_ok;
  if (root) {
    std::vector<StudyRow> rows;
    for (const std::string& text : gathered) {
      std::istringstream in(text);
      for (std::string line; std::getline(in, line);)
        if (!line.empty()) rows.push_back(row_from_json(line));
    }
    std::sort(rows.begin(), rows.end(),
              [](const StudyRow& a, const StudyRow& b) { return a.point < b.point; });
    const fs::path csv = out / "study.csv";
    write_file_atomically(csv.string(), study_csv(study, rows));
    std::size_t ran = 0, reused = 0, failed = 0;
    for (const StudyRow& r : rows) {
      (r.result.reused ? reused : ran) += 1;
      failed += r.result.ok() ? 0 : 1;
    }
    const PointResult& ref = rows[study.reference].result;
    nlohmann::ordered_json j;
    j["study"] = study.name;
    j["points"] = rows.size();
    j["ran"] = ran;
    j["reused"] = reused;
    j["failed"] = failed;
    j["reference"] = study.points[study.reference].id;
    j["reference_rule"] = study.named_reference ? "named" : "finest";
    j["reference_status"] = ref.status;
    j["ranks"] = comm.size();
    j["jobs"] = jobs;
    j["wall_seconds"] = seconds_since(start);
    write_file_atomically((out / "study.json").string(), j.dump(2) + "\n");
    log.info("study {}: {} points ({} run, {} from earlier, {} failed) in {:.1f} s -> {}",
             study.name, rows.size(), ran, reused, failed, seconds_since(start), csv.string());
    if (study.compares() && !ref.ok()) {
      log.error("the reference point {} failed ({}): the table has no errors",
                study.points[study.reference].id, ref.failure);
      code = exit_run_failed;
    }
    if (o.plot) plot(csv, log);
  }
  std::string code_text = std::to_string(code);
  comm.broadcast(code_text, 0);
  return std::stoi(code_text);
}

}  // namespace

int run_study(const StudyOptions& o) {
  std::unique_ptr<Communicator> comm;
  try {
    comm = study_communicator();
  } catch (const StudyUsageError& e) {
    if (launcher_rank() == 0) fmt::print(stderr, "error: {}\n", e.what());
    return exit_bad_scene;
  }
  try {
    return run_ranks(o, *comm);
  } catch (const SceneError& e) {
    // Every rank reads the same file and refuses it alike; one message is enough.
    if (comm->rank() == 0) fmt::print(stderr, "error: {}\n", e.what());
    return exit_bad_scene;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}{}\n",
               comm->size() > 1 ? fmt::format("[rank {}] ", comm->rank()) : "", e.what());
    if (comm->size() > 1) comm->abort(exit_error);
    return exit_error;
  }
}

}  // namespace bubbly
