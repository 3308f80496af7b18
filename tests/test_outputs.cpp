// Every file writer goes through src/io/output_file.hpp (issue 11): never onto an input of the run
// (by device and inode: hard links and symbolic links count), never replacing a link, device,
// fifo or directory, all or nothing; every command's stdout is checked (a full disk is exit 1);
// odd input files and options get messages that name what was given (docs/reliability.md).

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include "cli_support.hpp"

namespace fs = std::filesystem;
using balcal::test::contains;
using balcal::test::read_file;
using balcal::test::run_balcal;
using balcal::test::sample_path;
using balcal::test::write_file;

namespace {

std::string q(const fs::path& p) { return balcal::test::quoted(p); }

/// `balcal ARGS` with stdout on /dev/full; exit code and stderr.
balcal::test::CommandResult run_to_full(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "full_stderr.txt";
  const std::string cmd =
      std::string("'") + BALCAL_CLI + "' " + args + " >/dev/full 2>" + q(err) + " </dev/null";
  const int status = std::system(cmd.c_str());
  balcal::test::CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_file(err);
  return r;
}

/// `balcal ARGS` with `input` on stdin.
balcal::test::CommandResult run_with_stdin(const std::string& args, const fs::path& input,
                                           const fs::path& dir) {
  const fs::path out = dir / "stdin_stdout.txt";
  const fs::path err = dir / "stdin_stderr.txt";
  const std::string cmd = std::string("'") + BALCAL_CLI + "' " + args + " <" + q(input) + " >" +
                          q(out) + " 2>" + q(err);
  const int status = std::system(cmd.c_str());
  balcal::test::CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

/// Names in `dir` (to see that no temporary file was left behind).
std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// The TC positions of the sample (x-up, y-up, z-up rows) as a file of their own.
std::string tc_only_text() {
  std::string text = "inclination_deg,toolface_deg,ax,ay,az\n";
  const std::string sample = read_file(sample_path());
  std::size_t start = 0;
  while (start < sample.size()) {
    const std::size_t end = sample.find('\n', start);
    const std::string line = sample.substr(start, end - start);
    if (line.starts_with("90,0,") || line.starts_with("90,90,") || line.starts_with("0,0,"))
      text += line + "\n";
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return text;
}

}  // namespace

TEST_CASE("every writer refuses an input of the run, by path, hard link and symbolic link") {
  const fs::path dir = balcal::test::temp_dir("outputs_inputs");
  const fs::path data = dir / "s2.csv";
  fs::copy_file(sample_path(), data);
  const std::string original = read_file(data);
  fs::create_hard_link(data, dir / "hard.csv");
  fs::create_symlink(data, dir / "soft.csv");
  const auto model = run_balcal("simulate --print-model");
  REQUIRE(model.exit_code == 0);
  write_file(dir / "m.txt", model.out);
  write_file(dir / "log.csv", "ax,ay,az\n0.1,0.2,5\n");

  fs::create_hard_link(dir / "m.txt", dir / "hard_m.txt");
  fs::create_symlink(dir / "m.txt", dir / "soft_m.txt");
  struct Writer {
    std::string args;  ///< with TARGET for the output path
    fs::path input;    ///< the input it must not write onto
  };
  const std::vector<Writer> writers = {
      {"simulate --from " + q(data) + " --seed 5 -o TARGET", data},
      {"design --model " + q(dir / "m.txt") + " --trials 0 --plot TARGET", dir / "m.txt"},
      {"apply " + q(dir / "log.csv") + " --cal " + q(data) + " --method TC -o TARGET", data},
  };
  for (const Writer& w : writers) {
    const std::string before = read_file(w.input);
    const fs::path hard = w.input == data ? dir / "hard.csv" : dir / "hard_m.txt";
    const fs::path soft = w.input == data ? dir / "soft.csv" : dir / "soft_m.txt";
    for (const fs::path& target : {w.input, hard, soft}) {
      std::string args = w.args;
      args.replace(args.find("TARGET"), 6, q(target));
      INFO(args);
      const auto r = run_balcal(args);
      CHECK(r.exit_code == 2);
      CHECK(r.out.empty());
      CHECK(contains(r.err, "refused as output: it is "));
      CHECK(read_file(w.input) == before);
      CHECK(fs::is_symlink(soft));
    }
  }
  CHECK(read_file(data) == original);
  // The model file of design --model and the log of apply are inputs too.
  const auto onto_model =
      run_balcal("design --model " + q(dir / "m.txt") + " --trials 0 --plot " + q(dir / "m.txt"));
  CHECK(onto_model.exit_code == 2);
  CHECK(contains(onto_model.err, "m.txt: refused as output: it is an input of this run"));
  CHECK(read_file(dir / "m.txt") == model.out);
  const auto hard = run_balcal("simulate --from " + q(data) + " -o " + q(dir / "hard.csv"));
  CHECK(contains(hard.err, "it is an input of this run (the same file as " + data.string()));
  // stats --plot: a plot file that is a link to an input is refused.
  fs::create_directory(dir / "plots");
  fs::create_symlink(data, dir / "plots" / "errors_TC.svg");
  const auto plot = run_balcal("stats " + q(data) + " --plot " + q(dir / "plots"));
  CHECK(plot.exit_code == 2);
  CHECK(contains(plot.err, "errors_TC.svg: refused as output: it is a symbolic link"));
  CHECK(read_file(data) == original);
  // Nothing was left behind: no temporary files.
  CHECK(names_in(dir) == std::vector<std::string>{"hard.csv", "hard_m.txt", "log.csv", "m.txt",
                                                  "plots", "s2.csv", "soft.csv", "soft_m.txt"});
  fs::remove_all(dir);
}

TEST_CASE("every writer refuses a symbolic link, a device, a fifo and a directory") {
  const fs::path dir = balcal::test::temp_dir("outputs_kinds");
  write_file(dir / "t.txt", "keep\n");
  fs::create_symlink(dir / "t.txt", dir / "l.svg");
  REQUIRE(::mkfifo((dir / "fifo").c_str(), 0600) == 0);
  fs::create_directory(dir / "adir");
  write_file(dir / "log.csv", "ax,ay,az\n0.1,0.2,5\n");
  const std::vector<std::pair<fs::path, std::string>> targets = {
      {dir / "l.svg", "it is a symbolic link"},
      {"/dev/null", "it is a device"},
      {dir / "fifo", "it is a fifo"},
      {dir / "adir", "it is a directory"},
  };
  const std::vector<std::string> writers = {
      "design --trials 0 --plot ",
      "simulate -o ",
      "apply " + q(dir / "log.csv") + " --cal " + q(sample_path()) + " --method TC -o ",
  };
  for (const std::string& w : writers) {
    for (const auto& [target, rule] : targets) {
      INFO(w << target);
      const auto r = run_balcal(w + q(target));
      CHECK(r.exit_code == 2);
      CHECK(r.out.empty());
      CHECK(contains(r.err, target.string() + ": refused as output: " + rule));
    }
  }
  CHECK(fs::is_symlink(dir / "l.svg"));
  CHECK(read_file(dir / "t.txt") == "keep\n");
  struct stat st {};
  REQUIRE(::lstat((dir / "fifo").c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
  // stats --plot takes a directory: a file there is bad usage, a plot inside a fifo is refused.
  const auto not_dir = run_balcal("stats --plot " + q(dir / "t.txt"));
  CHECK(not_dir.exit_code == 2);
  CHECK(contains(not_dir.err, "--plot takes a directory, and this is not one"));
  fs::create_directory(dir / "plots");
  REQUIRE(::mkfifo((dir / "plots" / "errors_TC.svg").c_str(), 0600) == 0);
  const auto fifo_plot = run_balcal("stats --plot " + q(dir / "plots"));
  CHECK(fifo_plot.exit_code == 2);
  CHECK(contains(fifo_plot.err, "errors_TC.svg: refused as output: it is a fifo"));
  fs::remove_all(dir);
}

TEST_CASE("a write that fails is exit 1 naming the file, and leaves the target as it was") {
  const fs::path dir = balcal::test::temp_dir("outputs_fail");
  // A directory that does not exist: no temporary file can be made next to the target.
  for (const std::string& args :
       {std::string("design --trials 0 --plot "), std::string("simulate -o ")}) {
    const auto r = run_balcal(args + q(dir / "missing" / "x.out"));
    INFO(args);
    CHECK(r.exit_code == 1);
    CHECK(contains(r.err,
                   (dir / "missing" / "x.out").string() + ": cannot create a temporary file in"));
  }
  // A good run replaces a regular file whole and keeps its mode.
  write_file(dir / "old.csv", "old\n");
  fs::permissions(dir / "old.csv",
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  const auto ok = run_balcal("simulate -o " + q(dir / "old.csv"));
  CHECK(ok.exit_code == 0);
  CHECK(read_file(dir / "old.csv") == read_file(sample_path()));
  CHECK(fs::status(dir / "old.csv").permissions() ==
        (fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read));
  CHECK(names_in(dir) == std::vector<std::string>{"old.csv"});
  fs::remove_all(dir);
}

TEST_CASE("calibrate -o writes the matrices' --format to the file: what stdout gets without -o") {
  // (The firmware headers of --format cpp|c carry their creation time, to the second.)
  const fs::path dir = balcal::test::temp_dir("outputs_calibrate_o");
  for (const char* f : {"text", "json", "cpp-data"}) {
    INFO(f);
    const auto to_stdout = run_balcal(std::string("calibrate --format ") + f);
    REQUIRE(to_stdout.exit_code == 0);
    REQUIRE(!to_stdout.out.empty());
    const auto to_file =
        run_balcal(std::string("calibrate --format ") + f + " -o " + q(dir / "out.txt"));
    CHECK(to_file.exit_code == 0);
    CHECK(to_file.out.empty());
    CHECK(read_file(dir / "out.txt") == to_stdout.out);
  }
  fs::remove_all(dir);
}

TEST_CASE("every command and format checks stdout: /dev/full is exit 1 naming stdout") {
  if (!fs::exists("/dev/full")) return;
  const fs::path dir = balcal::test::temp_dir("outputs_full");
  write_file(dir / "log.csv", "ax,ay,az\n0.1,0.2,5\n");
  std::vector<std::string> runs;
  for (const char* f : {"text", "md", "csv", "json"}) {
    runs.push_back(std::string("stats --format ") + f);
    runs.push_back(std::string("design --trials 0 --format ") + f);
  }
  for (const char* f : {"text", "json", "cpp"})
    runs.push_back(std::string("calibrate --format ") + f);
  runs.push_back("simulate");
  runs.push_back("simulate --print-model");
  runs.push_back("apply " + q(dir / "log.csv") + " --cal " + q(sample_path()) + " --method EABC");
  runs.push_back("apply " + q(dir / "log.csv") + " --cal " + q(sample_path()) +
                 " --method TC --scalar float");
  runs.push_back("--help");
  runs.push_back("stats --help");
  for (const std::string& args : runs) {
    INFO(args);
    const auto r = run_to_full(args, dir);
    CHECK(r.exit_code == 1);
    CHECK(contains(r.err, "balcal: error: stdout: write failed"));
  }
  CHECK(contains(run_to_full("stats", dir).err, "No space left on device"));
  fs::remove_all(dir);
}

TEST_CASE("one exit-code rule: 0 ok, 1 I/O failure, 2 bad input or usage") {
  CHECK(run_balcal("design --trials 0").exit_code == 0);
  CHECK(run_balcal("design --trials 0 --plot /nonexistent_dir/x.svg").exit_code == 1);
  CHECK(run_balcal("design --trials 0 --plot /dev/null").exit_code == 2);
  CHECK(run_balcal("stats /nonexistent_file.csv").exit_code == 2);
  CHECK(run_balcal("stats --format pdf").exit_code == 2);
}

TEST_CASE("a directory given as an input file is named as one, in every command") {
  const fs::path dir = balcal::test::temp_dir("outputs_dir_input");
  write_file(dir / "log.csv", "ax,ay,az\n0.1,0.2,5\n");
  const std::string d = q(dir);
  for (const std::string& args :
       {"stats " + d, "calibrate " + d, "design --trials 0 --model " + d, "simulate --model " + d,
        "simulate --from " + d, "stats --cal " + d,
        "apply " + d + " --cal " + q(sample_path()) + " --method TC",
        "apply " + q(dir / "log.csv") + " --cal " + d + " --method TC"}) {
    INFO(args);
    const auto r = run_balcal(args);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(contains(r.err, dir.string() + ": is a directory, not a file"));
  }
  fs::remove_all(dir);
}

TEST_CASE("numeric options: what was given, what is allowed, in the option's unit") {
  CHECK(run_balcal("stats --set-tolerance 0").exit_code == 0);  // docs/csv.md: >= 0
  const auto negative = run_balcal("stats --set-tolerance -1");
  CHECK(negative.exit_code == 2);
  CHECK(contains(negative.err, "--set-tolerance: expected a number of degrees >= 0, got '-1'"));
  CHECK(negative.err.size() < 200);  // no DBL_MAX with 309 digits
  CHECK(contains(run_balcal("calibrate --position-tolerance abc").err,
                 "--position-tolerance: expected a number of degrees >= 0, got 'abc'"));
  CHECK(contains(run_balcal("stats --set-tolerance nan").err, "got 'nan'"));
  const auto threads = run_balcal("design --trials 0 --threads two");
  CHECK(threads.exit_code == 2);
  CHECK(contains(threads.err,
                 "--threads: expected a whole number of threads from 0 to 1024, "
                 "got 'two'"));
  const auto apply_threads = run_balcal("apply x.csv --cal x.csv --method TC --threads two");
  CHECK(apply_threads.exit_code == 2);
  CHECK(contains(apply_threads.err,
                 "--threads: expected a whole number of threads from 0 to 64, got 'two'"));
  CHECK(contains(run_balcal("design --trials many").err,
                 "--trials: expected a whole number of trials from 0 to"));
  const auto wide = run_balcal("stats --set-tolerance 10");
  CHECK(wide.exit_code == 2);
  CHECK(contains(wide.err, "within the set tolerance of 10° of I = 0°"));
  CHECK(contains(wide.err, "a smaller --set-tolerance keeps low sets"));
}

TEST_CASE("TC calibrates from a file of x-up, y-up and z-up alone") {
  const fs::path dir = balcal::test::temp_dir("outputs_tc_only");
  write_file(dir / "tc.csv", tc_only_text());
  const auto cal = run_balcal("calibrate " + q(dir / "tc.csv") + " --method TC --format json");
  CHECK(cal.exit_code == 0);
  CHECK(contains(cal.out, "\"method\": \"TC\""));
  // The same matrix as from the whole sample (TC uses only these positions).
  const auto full = run_balcal("calibrate --method TC --format cpp-data");
  const auto only = run_balcal("calibrate " + q(dir / "tc.csv") + " --method TC --format cpp-data");
  REQUIRE(only.exit_code == 0);
  // The calibration file and the firmware headers, too: one correction at I = 0°.
  const fs::path tool = dir / "tc.json";
  REQUIRE(run_balcal("calibrate " + q(dir / "tc.csv") + " --method TC -o " + q(tool)).exit_code ==
          0);
  CHECK(contains(read_file(tool), "\"set_inclination_deg\": 0"));
  for (const std::string f : {"cpp", "c"}) {
    const auto header = run_balcal("calibrate " + q(dir / "tc.csv") + " --method TC --format " + f);
    CHECK(header.exit_code == 0);
    CHECK(contains(header.out, "Method: TC"));
  }
  const auto matrix_of = [](const std::string& text) {
    const std::size_t at = text.find("matrix = ");
    return text.substr(at, text.find("};", at) - at);
  };
  CHECK(matrix_of(only.out) == matrix_of(full.out));
  write_file(dir / "log.csv", "ax,ay,az\n0.1,0.2,5\n");
  for (const std::string& ic : {std::string(""), std::string(" --cal-inclination 1.2")}) {
    const auto a = run_balcal("apply " + q(dir / "log.csv") + " --cal " + q(dir / "tc.csv") +
                              " --method TC" + ic);
    INFO(ic);
    CHECK(a.exit_code == 0);
    CHECK(a.out ==
          run_balcal("apply " + q(dir / "log.csv") + " --cal " + q(sample_path()) + " --method TC")
              .out);
  }
  // Other methods still need their set.
  CHECK(run_balcal("calibrate " + q(dir / "tc.csv") + " --method ABC").exit_code == 2);
  fs::remove_all(dir);
}

TEST_CASE("odd files get their own hint; non-ASCII bytes are escaped in messages") {
  const fs::path dir = balcal::test::temp_dir("outputs_odd");
  const std::string header = "inclination_deg,toolface_deg,ax,ay,az\n";
  write_file(dir / "trailing.csv", header + "90,0,5.0,0.0,0.0,\n90,90,0.0,5.0,0.0,\n");
  const auto trailing = run_balcal("stats " + q(dir / "trailing.csv"));
  CHECK(trailing.exit_code == 2);
  CHECK(contains(trailing.err, "the row ends with a comma"));
  CHECK(!contains(trailing.err, "decimal comma"));
  write_file(dir / "nbsp.csv", header + "1,0,0.1\xC2\xA0,0.2,5\n");
  const auto nbsp = run_balcal("stats " + q(dir / "nbsp.csv"));
  CHECK(contains(nbsp.err, "not a number: '0.1\\xC2\\xA0'"));
  write_file(dir / "bom2.csv", header +
                                   "\xEF\xBB\xBF"
                                   "1,0,0.1,0.2,5\n");
  CHECK(contains(run_balcal("stats " + q(dir / "bom2.csv")).err, "'\\xEF\\xBB\\xBF1'"));
  std::string utf16;
  for (const char c : header + "1,0,0.1,0.2,5\n") {
    utf16 += c;
    utf16 += '\0';
  }
  write_file(dir / "utf16.csv", utf16);
  const auto u16 = run_balcal("stats " + q(dir / "utf16.csv"));
  CHECK(u16.exit_code == 2);
  CHECK(contains(u16.err, "it looks UTF-16 encoded (without a byte-order mark)"));
  write_file(dir / "cr.csv", "inclination_deg,toolface_deg,ax,ay,az\r1,0,0.1,0.2,5\r");
  const auto cr = run_balcal("stats " + q(dir / "cr.csv"));
  CHECK(cr.exit_code == 2);
  CHECK(contains(cr.err, "the file's lines end with CR only"));
  // Model files take the UTF-8 byte-order mark as CSV files do; their messages escape too.
  write_file(dir / "bom.txt", "\xEF\xBB\xBFseed = 5\n");
  const auto bom = run_balcal("simulate --model " + q(dir / "bom.txt") + " --print-model");
  CHECK(bom.exit_code == 0);
  CHECK(contains(bom.out, "seed = 5\n"));
  write_file(dir / "bom_sample.csv", "\xEF\xBB\xBF" + read_file(sample_path()));
  CHECK(run_balcal("simulate --from " + q(dir / "bom_sample.csv")).out == read_file(sample_path()));
  write_file(dir / "nb.txt", "seed\xC2\xA0= 5\n");
  CHECK(contains(run_balcal("simulate --model " + q(dir / "nb.txt")).err, "\\xC2\\xA0"));
  fs::remove_all(dir);
}

TEST_CASE("a mistyped command gets the nearest command's name") {
  const auto r = run_balcal("stat");
  CHECK(r.exit_code == 2);
  CHECK(contains(r.err, "unknown command 'stat'; did you mean 'stats'?"));
  CHECK(contains(run_balcal("calibrat").err, "did you mean 'calibrate'?"));
  CHECK(contains(run_balcal("frobnicate").err, "unknown command 'frobnicate' (commands: stats"));
}

TEST_CASE("'-' is standard input wherever a file is read once, refused the same way elsewhere") {
  const fs::path dir = balcal::test::temp_dir("outputs_stdin");
  const fs::path sample = sample_path();
  const auto stats = run_with_stdin("stats -", sample, dir);
  CHECK(stats.exit_code == 0);
  CHECK(contains(stats.out, "Source: stdin"));
  const auto by_file = run_balcal("stats");
  CHECK(stats.out.substr(stats.out.find("Table:")) ==
        by_file.out.substr(by_file.out.find("Table:")));
  CHECK(run_with_stdin("calibrate - --format json", sample, dir).exit_code == 0);
  const auto from = run_with_stdin("simulate --from -", sample, dir);
  CHECK(from.exit_code == 0);
  CHECK(from.out == read_file(sample));
  const auto model = run_balcal("simulate --print-model");
  write_file(dir / "m.txt", model.out);
  CHECK(run_with_stdin("design --trials 0 --model -", dir / "m.txt", dir).exit_code == 0);
  CHECK(run_with_stdin("simulate --model - --print-model", dir / "m.txt", dir).out == model.out);
  write_file(dir / "log.csv", "ax,ay,az\n0.1,0.2,5\n");
  const auto log =
      run_with_stdin("apply - --cal " + q(sample) + " --method EABC", dir / "log.csv", dir);
  CHECK(log.exit_code == 0);
  CHECK(log.out ==
        run_balcal("apply " + q(dir / "log.csv") + " --cal " + q(sample) + " --method EABC").out);
  // Read twice (--cal-inclination lowest) or twice from one stdin: refused, saying why.
  const auto twice =
      run_with_stdin("apply " + q(dir / "log.csv") + " --cal - --method EABC", sample, dir);
  CHECK(twice.exit_code == 2);
  CHECK(contains(twice.err, "--cal: '-' (standard input) is not accepted here"));
  const auto two = run_with_stdin("stats - -", sample, dir);
  CHECK(two.exit_code == 2);
  CHECK(contains(two.err, "standard input is read only once per run"));
  fs::remove_all(dir);
}

TEST_CASE("simulate rejects empty lists and streams its output in bounded memory") {
  const auto empty = run_balcal("simulate --sets-deg ''");
  CHECK(empty.exit_code == 2);
  CHECK(contains(empty.err, "--sets-deg: empty list"));
  CHECK(empty.out.empty());
  const fs::path dir = balcal::test::temp_dir("outputs_stream");
  write_file(dir / "m.txt", "sets_deg =\n");
  CHECK(contains(run_balcal("simulate --model " + q(dir / "m.txt")).err, "empty list"));
  // 10⁶ rows (about 40 MB of text) to a file: the peak RSS of the child stays small.
  const std::string cmd = std::string("'") + BALCAL_CLI +
                          "' simulate --toolface-step-deg 0.0018 --readings-per-position 1 -o " +
                          q(dir / "big.csv");
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  struct rusage usage {};
  REQUIRE(::wait4(pid, &status, 0, &usage) == pid);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  const auto bytes = fs::file_size(dir / "big.csv");
  INFO("file " << bytes / 1024 << " KiB, peak RSS " << usage.ru_maxrss << " KiB");
  CHECK(bytes > 30u * 1024 * 1024);
  // Far below the file's size (AddressSanitizer's shadow memory counts: a larger bound there).
  CHECK(usage.ru_maxrss < (balcal::test::kAddressSanitizer ? 256 : 16) * 1024);
  fs::remove_all(dir);
}
