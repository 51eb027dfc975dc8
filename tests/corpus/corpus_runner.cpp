// The bad-input corpus runner (tests/corpus/README.md): runs one case of cases.txt, or all.
//
//   tx_corpus TABLE TRIAXKIT GEN WORK [ID...]
//
// Per case: a fresh work folder; the setup (sh, with $S = sample_data, $C = the corpus folder,
// $GEN = the generator, $TX = the binary); every `$C/...` or `$S/...` argument is copied into the
// folder and replaced by its name; every file then present is an input and is hashed. The
// command runs with a time limit; the case passes when it exited (no signal, no time-out) with
// the expected code, its first stderr line matches the pattern, a failure (exit 2) printed
// exactly one stderr line "error: ...", no sanitizer report, every input is unchanged, and a
// failed command other than simulate/demo/study left no new `.partial` file.
// Exit: 0 all passed, 1 a case failed, 77 every case asked for was skipped (cannot drop root).
#include <fcntl.h>
#include <grp.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Case {
  std::string id;
  int exit = 0;
  std::set<std::string>
      flags;  ///< "nobody": run unprivileged (root: as nobody); "replaces=F": F is a leftover the command may replace
  std::string setup;    ///< sh commands, "-" = none
  std::string args;     ///< triaxkit arguments (shell-like quoting)
  std::string pattern;  ///< ECMAScript regex on the first stderr line
  int line = 0;         ///< line in the table
};

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

/// `id | exit | flags | setup | args | pattern`; the pattern is the rest of the line (may hold '|').
std::vector<Case> read_table(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot read the case table");
  std::vector<Case> cases;
  std::set<std::string> ids;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    std::vector<std::string> f;
    std::size_t pos = 0;
    for (int k = 0; k < 5; ++k) {
      const std::size_t bar = line.find(" | ", pos);
      if (bar == std::string::npos)
        throw std::runtime_error(p.string() + ":" + std::to_string(n) + ": expected 6 fields separated by ' | '");
      f.push_back(trim(line.substr(pos, bar - pos)));
      pos = bar + 3;
    }
    f.push_back(trim(line.substr(pos)));
    Case c;
    c.id = f[0];
    c.exit = std::stoi(f[1]);
    if (f[2] != "-") {
      std::stringstream ss(f[2]);
      std::string flag;
      while (std::getline(ss, flag, ',')) c.flags.insert(trim(flag));
    }
    c.setup = f[3] == "-" ? "" : f[3];
    c.args = f[4];
    c.pattern = f[5];
    c.line = n;
    if (!ids.insert(c.id).second)
      throw std::runtime_error(p.string() + ":" + std::to_string(n) + ": duplicate id " + c.id);
    cases.push_back(c);
  }
  return cases;
}

/// Splits like a shell: blanks separate words; '...' and "..." quote (no escapes inside '...').
std::vector<std::string> split_words(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  bool have = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\'' || c == '"') {
      const std::size_t end = s.find(c, i + 1);
      if (end == std::string::npos) throw std::runtime_error("unbalanced quote in: " + s);
      cur += s.substr(i + 1, end - i - 1);
      have = true;
      i = end;
    } else if (c == ' ' || c == '\t') {
      if (have) out.push_back(cur);
      cur.clear();
      have = false;
    } else {
      cur += c;
      have = true;
    }
  }
  if (have) out.push_back(cur);
  return out;
}

std::uint64_t hash_file(const fs::path& p) {  // FNV-1a 64 of the bytes
  std::ifstream in(p, std::ios::binary);
  std::uint64_t h = 1469598103934665603ULL;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    for (std::streamsize k = 0; k < in.gcount(); ++k) h = (h ^ static_cast<unsigned char>(buf[k])) * 1099511628211ULL;
  }
  return h;
}

/// Every regular file below `dir` (relative path -> hash, size); unreadable ones hashed as root can.
std::map<std::string, std::pair<std::uint64_t, std::uintmax_t>> snapshot(const fs::path& dir) {
  std::map<std::string, std::pair<std::uint64_t, std::uintmax_t>> m;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
    m[fs::relative(it->path(), dir).string()] = {hash_file(it->path()), it->file_size(ec)};
  }
  return m;
}

void make_writable(const fs::path& dir) {  // so that a case's chmod does not block the cleanup
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (!it->is_symlink(ec)) fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
  }
}

struct Env {
  fs::path table_dir, sample_data, triaxkit, gen, work;
  int timeout_s = 30;
};

struct Outcome {
  int code = -1, signal = 0;
  bool timed_out = false;
  double seconds = 0;
  std::string err;
};

Outcome run_command(const std::vector<std::string>& argv, const fs::path& dir, bool drop_root, int timeout_s) {
  const fs::path out = dir / ".tx_corpus_stdout", err = dir / ".tx_corpus_stderr";
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    if (chdir(dir.c_str()) != 0) _exit(126);
    const int fo = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666),
              fe = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    const int fi = open("/dev/null", O_RDONLY);
    if (fo < 0 || fe < 0 || fi < 0) _exit(126);
    dup2(fi, 0);
    dup2(fo, 1);
    dup2(fe, 2);
    if (drop_root && geteuid() == 0) {
      if (setgroups(0, nullptr) != 0 || setgid(65534) != 0 || setuid(65534) != 0) _exit(125);
    }
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(127);
  }
  Outcome o;
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(timeout_s)) {
      kill(-pid, SIGKILL);
      waitpid(pid, &status, 0);
      o.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (WIFEXITED(status)) o.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
  std::ifstream e(err);
  std::stringstream ss;
  ss << e.rdbuf();
  o.err = ss.str();
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  return o;
}

/// The case's setup: `sh -ec SETUP` in the work folder with S, C, GEN and TX set.
bool run_setup(const std::string& setup, const fs::path& dir, const Env& env, const fs::path& binary) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(126);
    setenv("S", env.sample_data.c_str(), 1);
    setenv("C", env.table_dir.c_str(), 1);
    setenv("GEN", env.gen.c_str(), 1);
    setenv("TX", binary.c_str(), 1);
    execl("/bin/sh", "sh", "-ec", setup.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

/// Runs one case; returns "" on success, else what failed. `skipped` is set when the case
/// needs an unprivileged user this machine cannot give.
std::string run_case(const Case& c, const Env& env, bool& skipped, double& seconds) {
  skipped = false;
  const bool nobody = c.flags.count("nobody") > 0;
  fs::path dir = env.work / c.id;
  fs::path binary = env.triaxkit;
  std::error_code ec;
  if (nobody && geteuid() == 0) {
    // An unprivileged user must reach the folder and the binary: both go to a fresh folder
    // under the system temp (the source tree may sit below a private home).
    char tmpl[] = "/tmp/tx_corpus_XXXXXX";
    if (!mkdtemp(tmpl)) return "cannot make a temp folder";
    dir = fs::path(tmpl) / c.id;
    fs::create_directories(dir);
    fs::permissions(tmpl, fs::perms::all, ec);
    binary = fs::path(tmpl) / "triaxkit";
    fs::copy_file(env.triaxkit, binary, ec);
    if (ec) {
      skipped = true;
      return "cannot copy the binary for the unprivileged run: " + ec.message();
    }
    fs::permissions(binary,
                    fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                        fs::perms::others_exec,
                    ec);
  } else {
    make_writable(dir);
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
  }
  if (nobody) fs::permissions(dir, fs::perms::all, ec);
  // Arguments: copy $C/... and $S/... into the folder.
  std::vector<std::string> argv = {binary.string()};
  for (std::string w : split_words(c.args == "-" ? "" : c.args)) {
    for (const auto& [var, root] : {std::pair<std::string, fs::path>{"$C/", env.table_dir}, {"$S/", env.sample_data}}) {
      if (w.rfind(var, 0) != 0) continue;
      const fs::path src = root / w.substr(var.size());
      const fs::path dst = dir / src.filename();
      if (!fs::exists(dst)) fs::copy(src, dst, fs::copy_options::recursive, ec);
      if (ec) return "cannot copy " + src.string() + ": " + ec.message();
      w = src.filename().string();
    }
    argv.push_back(w);
  }
  if (!c.setup.empty() && !run_setup(c.setup, dir, env, binary)) return "setup failed: " + c.setup;
  const auto before = snapshot(dir);
  const Outcome o = run_command(argv, dir, nobody, env.timeout_s);
  seconds = o.seconds;
  const auto after = snapshot(dir);
  if (std::getenv("TX_CORPUS_SHOW"))  // writing cases: what the command said
    std::cout << "SHOW " << c.id << " exit " << o.code << " " << o.seconds << " s: " << o.err
              << (o.err.empty() ? "\n" : "");
  std::vector<std::string> problems;
  if (o.timed_out)
    problems.push_back("hang: killed after " + std::to_string(env.timeout_s) + " s");
  else if (o.signal)
    problems.push_back(std::string("crash: signal ") + strsignal(o.signal));
  else if (o.code == 125 && nobody)
    problems.push_back("cannot drop privileges");
  else if (o.code != c.exit)
    problems.push_back("exit " + std::to_string(o.code) + ", expected " + std::to_string(c.exit));
  std::string first = o.err.substr(0, o.err.find('\n'));
  const std::size_t lines = static_cast<std::size_t>(std::count(o.err.begin(), o.err.end(), '\n')) +
                            (!o.err.empty() && o.err.back() != '\n' ? 1 : 0);
  if (!std::regex_search(first, std::regex(c.pattern)))
    problems.push_back("first stderr line does not match /" + c.pattern + "/");
  if (c.exit == 2 && (lines != 1 || first.rfind("error: ", 0) != 0))
    problems.push_back("expected one stderr line 'error: ...', got " + std::to_string(lines) + " lines");
  for (const char* s : {"runtime error:", "AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer"})
    if (o.err.find(s) != std::string::npos) problems.push_back(std::string("sanitizer report (") + s + ")");
  for (const auto& [name, h] : before) {
    if (c.flags.count("replaces=" + name)) continue;  // a leftover of an earlier output, not an input
    auto it = after.find(name);
    if (it == after.end())
      problems.push_back("input " + name + " was removed");
    else if (it->second != h)
      problems.push_back("input " + name + " changed");
  }
  const std::string command = argv.size() > 1 ? argv[1] : "";
  if (o.code != 0 && command != "simulate" && command != "demo" && command != "study")
    for (const auto& [name, h] : after)
      if (!before.count(name) && name.size() > 8 && name.substr(name.size() - 8) == ".partial")
        problems.push_back("left " + name + " behind");
  if (problems.empty()) {
    make_writable(dir);
    fs::remove_all(nobody && geteuid() == 0 ? dir.parent_path() : dir, ec);
    return "";
  }
  std::string msg;
  for (const auto& p : problems) msg += (msg.empty() ? "" : "; ") + p;
  return msg + "\n    stderr: " + (o.err.empty() ? "(empty)" : o.err.substr(0, 2000)) +
         "    work folder: " + dir.string();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: tx_corpus TABLE TRIAXKIT GEN WORK [ID...]\n";
    return 2;
  }
  try {
    Env env;
    const fs::path table = fs::absolute(argv[1]);
    env.table_dir = table.parent_path();
    env.sample_data = env.table_dir.parent_path().parent_path() / "sample_data";
    env.triaxkit = fs::absolute(argv[2]);
    env.gen = fs::absolute(argv[3]);
    env.work = fs::absolute(argv[4]);
    if (const char* t = std::getenv("TX_CORPUS_TIMEOUT")) env.timeout_s = std::atoi(t);
    fs::create_directories(env.work);
    std::vector<Case> cases = read_table(table);
    std::set<std::string> want(argv + 5, argv + argc);
    if (want.count("--list")) {
      for (const Case& c : cases) std::cout << c.id << "\n";
      return 0;
    }
    int failed = 0, passed = 0, skipped = 0;
    double worst = 0;
    std::string worst_id;
    for (const Case& c : cases) {
      if (!want.empty() && !want.count(c.id)) continue;
      bool skip = false;
      double sec = 0;
      const std::string r = run_case(c, env, skip, sec);
      if (sec > worst) {
        worst = sec;
        worst_id = c.id;
      }
      if (skip) {
        ++skipped;
        std::cout << "SKIP " << c.id << ": " << r << "\n";
      } else if (r.empty()) {
        ++passed;
      } else {
        ++failed;
        std::cout << "FAIL " << c.id << " (" << table.filename().string() << ":" << c.line << "): " << r << "\n";
      }
    }
    std::cout << passed << " passed, " << failed << " failed, " << skipped << " skipped; slowest " << worst_id << " "
              << worst << " s\n";
    if (failed) return 1;
    return passed == 0 && skipped > 0 ? 77 : 0;
  } catch (const std::exception& e) {
    std::cerr << "tx_corpus: " << e.what() << "\n";
    return 1;
  }
}
