// bench_studio_stalls: the recorded interaction log behind issue 7's goal "no UI-thread stall over
// 50 ms while recording, prepping or training". It drives the real studio window (1280×800) through
// an idle spell, a recording from the emulated QTM tracker, prep of a session (repeated for the
// spell) and training on its corpus, and logs on the UI thread
//   - every tick of a 5 ms timer (a gap between ticks is a stall: nothing else could run either),
//   - every event the UI thread dispatches (QApplication::notify): its wall time, the UI thread's
//     own CPU time in it and its major page faults, and the paints inside window updates,
// and, on one thread pinned to each CPU (real-time priority when the process may have it), every
// wake-up of a 1 ms sleep that comes more than 2 ms late. Those threads do nothing else, so when
// one is late its CPU was not running at all (this VM's hypervisor pauses its vCPUs for tens of
// ms); each gap is reported raw and net of the time a CPU was paused during it.
// Run: `xvfb-run -a -s "-screen 0 1280x800x24" build/bin/bench_studio_stalls [--seconds S]
//       [--sentences N] [--log FILE]`. S: the idle, recording and prep spells (default 10);
//       N: prompts per emotion of the simulated session that is served, prepared and trained on
//       (default 20); FILE: a CSV of every gap over 20 ms with the longest event inside it.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <QApplication>
#include <QComboBox>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QMetaEnum>
#include <QSpinBox>
#include <QThread>
#include <QTimer>

#include "acquisition/qtm/tracker_server.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/prep_panel.h"
#include "viewer/recording_panel.h"
#include "viewer/recording_worker.h"
#include "viewer/studio_context.h"
#include "viewer/training_panel.h"
#include "viewer/vtk_gl_widget.h"

namespace {

namespace fs = std::filesystem;
using namespace facecap;

std::int64_t NowNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

std::int64_t ThreadCpuNs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

struct Interval {
  std::int64_t begin_ns, end_ns;
};

// One event dispatch on the UI thread: an outermost one, or a paint inside one.
struct DispatchRecord {
  std::int64_t begin_ns, duration_ns;
  int type;
  int depth;                   // 0: outermost; else a paint inside it
  long major_faults;           // page faults that read from disk while it ran (outermost only)
  long minor_faults;           // page faults served from memory (outermost only)
  long preemptions;            // times the UI thread was switched out involuntarily (outermost only)
  std::int64_t cpu_ns;         // the UI thread's own CPU time in it (the rest it waited)
  const char* receiver_class;  // static strings from the meta-object system
};

// This thread's page faults and involuntary context switches so far. A major fault reads code or
// data back from disk (this VM's DAMON evicts cold file pages, such as rarely run library code).
struct ThreadCounters {
  long major_faults = 0, minor_faults = 0, preemptions = 0;
};
ThreadCounters Counters() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return {usage.ru_majflt, usage.ru_minflt, usage.ru_nivcsw};
}

class LoggingApplication : public QApplication {
 public:
  using QApplication::QApplication;
  bool notify(QObject* receiver, QEvent* event) override {
    if (QThread::currentThread() != thread()) return QApplication::notify(receiver, event);
    // Outermost dispatches, and paints inside them (where a frame's time goes).
    if (depth_ > 0 && event->type() != QEvent::Paint) return QApplication::notify(receiver, event);
    const int depth = depth_++;
    const ThreadCounters before = depth == 0 ? Counters() : ThreadCounters{};
    const std::int64_t cpu_before = ThreadCpuNs();
    const std::int64_t begin = NowNs();
    const int type = event->type();  // the event may be deleted by its handler
    const char* receiver_class = receiver->metaObject()->className();
    const bool result = QApplication::notify(receiver, event);
    // Never past the reservation: a reallocation would be a stall of its own.
    if (logging_ && log_.size() < log_.capacity()) {
      const std::int64_t duration = NowNs() - begin, cpu = ThreadCpuNs() - cpu_before;
      const ThreadCounters after = depth == 0 ? Counters() : ThreadCounters{};
      log_.push_back({begin, duration, type, depth, after.major_faults - before.major_faults,
                      after.minor_faults - before.minor_faults, after.preemptions - before.preemptions, cpu,
                      receiver_class});
    }
    --depth_;
    return result;
  }
  void StartLogging() {
    log_.reserve(4 << 20);  // ~200 MB of address space; a run dispatches well under a million
    logging_ = true;
  }
  const std::vector<DispatchRecord>& log() const { return log_; }

 private:
  int depth_ = 0;
  bool logging_ = false;
  std::vector<DispatchRecord> log_;
};

// Sleeps 1 ms at a time on one CPU and keeps every wake-up more than 2 ms late as [due, woke].
class PauseProbe {
 public:
  explicit PauseProbe(int cpu) {
    thread_ = std::thread([this] { Run(); });
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    pinned_ = pthread_setaffinity_np(thread_.native_handle(), sizeof set, &set) == 0;
    sched_param param{};
    param.sched_priority = 50;
    realtime_ = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &param) == 0;
  }
  ~PauseProbe() { Stop(); }
  bool realtime() const { return realtime_; }
  bool pinned() const { return pinned_; }
  // Stops the probe and returns what it saw.
  std::vector<Interval> Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return late_;
  }

 private:
  void Run() {
    late_.reserve(1 << 16);
    std::int64_t due = NowNs();
    while (!stop_) {
      due += 1000000;
      const std::int64_t now0 = NowNs();
      if (due < now0) due = now0 + 1000000;
      timespec t{static_cast<time_t>(due / 1000000000), static_cast<long>(due % 1000000000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
      const std::int64_t woke = NowNs();
      if (woke - due > 2000000 && late_.size() < late_.capacity()) late_.push_back({due, woke});
    }
  }
  std::thread thread_;
  std::atomic<bool> stop_{false};
  bool realtime_ = false, pinned_ = false;
  std::vector<Interval> late_;
};

// The union of intervals, sorted and without overlaps.
std::vector<Interval> Union(std::vector<Interval> all) {
  std::sort(all.begin(), all.end(), [](const Interval& a, const Interval& b) { return a.begin_ns < b.begin_ns; });
  std::vector<Interval> merged;
  for (const Interval& i : all)
    if (!merged.empty() && i.begin_ns <= merged.back().end_ns) merged.back().end_ns = std::max(merged.back().end_ns, i.end_ns);
    else merged.push_back(i);
  return merged;
}

// Runs a real event loop (as the studio's main loop, no busy polling) until done() or the timeout.
bool Wait(const std::function<bool()>& done, int timeout_ms) {
  if (done()) return true;
  QEventLoop loop;
  QTimer poll, deadline;
  QObject::connect(&poll, &QTimer::timeout, [&] {
    if (done()) loop.quit();
  });
  QObject::connect(&deadline, &QTimer::timeout, &loop, &QEventLoop::quit);
  poll.start(10);
  deadline.setSingleShot(true);
  deadline.start(timeout_ms);
  loop.exec();
  return done();
}

void Pump(int ms) {
  Wait([] { return false; }, ms);
}

bool WaitForJob(viewer::BackgroundJob* job, int timeout_ms) {
  if (!job) return false;
  bool done = false, ok = false;
  QObject::connect(job, &viewer::BackgroundJob::Finished, [&](bool s, const QString&) {
    done = true;
    ok = s;
  });
  return Wait([&] { return done; }, timeout_ms) && ok;
}

// Time the hypervisor says it ran something else on this VM's CPUs (the steal column of
// /proc/stat, summed over CPUs, ms). It would also count preemptions too short for the probes,
// which slow the UI thread without stopping it; this VM's host reports only part of its pauses.
double StealMs() {
  std::ifstream stat("/proc/stat");
  std::string cpu;
  double user, nice, system, idle, iowait, irq, softirq, steal;
  if (!(stat >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal) || cpu != "cpu") return 0.0;
  return steal * 1000.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Phase {
  std::string name;
  Interval span{0, 0};
  double steal_ms = 0.0;
};

std::int64_t Overlap(const Interval& a, const std::vector<Interval>& pauses) {
  std::int64_t total = 0;
  for (const Interval& p : pauses) total += std::max<std::int64_t>(0, std::min(a.end_ns, p.end_ns) - std::max(a.begin_ns, p.begin_ns));
  return total;
}

// The longest outermost dispatch overlapping `span`, and the major page faults of all of them.
const DispatchRecord* LongestIn(const std::vector<DispatchRecord>& log, const Interval& span) {
  const DispatchRecord* longest = nullptr;
  for (const DispatchRecord& r : log)
    if (r.depth == 0 && r.begin_ns < span.end_ns && r.begin_ns + r.duration_ns > span.begin_ns &&
        (!longest || r.duration_ns > longest->duration_ns))
      longest = &r;
  return longest;
}

long FaultsIn(const std::vector<DispatchRecord>& log, const Interval& span) {
  long faults = 0;
  for (const DispatchRecord& r : log)
    if (r.depth == 0 && r.begin_ns < span.end_ns && r.begin_ns + r.duration_ns > span.begin_ns) faults += r.major_faults;
  return faults;
}

const char* EventName(int type) {
  static const QMetaEnum meta = QMetaEnum::fromType<QEvent::Type>();
  const char* name = meta.valueToKey(type);
  return name ? name : "user";
}

void Report(const Phase& phase, const std::vector<std::int64_t>& ticks, const std::vector<Interval>& pauses,
            const std::vector<DispatchRecord>& log, std::ofstream* csv) {
  std::vector<Interval> gaps;
  for (std::size_t i = 1; i < ticks.size(); ++i)
    if (ticks[i - 1] >= phase.span.begin_ns && ticks[i] <= phase.span.end_ns) gaps.push_back({ticks[i - 1], ticks[i]});
  if (gaps.empty()) return;
  std::vector<double> raw, net;
  int over50 = 0, over50_net = 0, over50_net_faulting = 0;
  double worst_net = 0;
  Interval worst_net_gap{0, 0};
  for (const Interval& g : gaps) {
    const double ms = (g.end_ns - g.begin_ns) / 1e6;
    const double net_ms = ms - Overlap(g, pauses) / 1e6;
    raw.push_back(ms);
    net.push_back(net_ms);
    over50 += ms > 50;
    over50_net += net_ms > 50;
    if (net_ms > 50) over50_net_faulting += FaultsIn(log, g) > 0;
    if (net_ms > worst_net) worst_net = net_ms, worst_net_gap = g;
  }
  auto quantile = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  };
  // The longest dispatch in the gap that stays longest once CPU pauses are taken out.
  const DispatchRecord* culprit = LongestIn(log, worst_net_gap);
  const double seconds = (phase.span.end_ns - phase.span.begin_ns) / 1e9;
  const double paused = Overlap(phase.span, pauses) / 1e6;
  std::printf("%-9s %6.1f s  ticks %6zu  gap p50 %5.1f  p99 %6.1f  max %6.1f ms  (>50 ms: %d)  | net of pauses: "
              "p99 %6.1f  max %6.1f ms (>50 ms: %d)  | CPUs paused %.0f ms, stolen %.0f ms",
              phase.name.c_str(), seconds, gaps.size(), quantile(raw, 0.5), quantile(raw, 0.99),
              *std::max_element(raw.begin(), raw.end()), over50, quantile(net, 0.99), worst_net, over50_net, paused, phase.steal_ms);
  if (over50_net > 0) std::printf("\n          of the gaps over 50 ms net of pauses, %d read pages from disk", over50_net_faulting);
  if (culprit) {
    std::printf("\n          longest event in that gap: %s to %s, %.1f ms (UI thread on a CPU %.1f ms; page faults %ld "
                "major, %ld minor; preempted %ld times)", EventName(culprit->type), culprit->receiver_class,
                culprit->duration_ns / 1e6, culprit->cpu_ns / 1e6, culprit->major_faults, culprit->minor_faults,
                culprit->preemptions);
    for (const DispatchRecord& r : log)
      if (r.depth > 0 && r.begin_ns >= culprit->begin_ns && r.begin_ns < culprit->begin_ns + culprit->duration_ns &&
          r.duration_ns > 1000000)
        std::printf("; paint of %s %.1f ms (CPU %.1f)", r.receiver_class, r.duration_ns / 1e6, r.cpu_ns / 1e6);
  }
  std::printf("\n");
  // Window updates in the phase: their time, the 3D views' paints inside them (VTK render,
  // read-back, drawing the frame) and the rest (the other widgets' paints and the flush).
  std::vector<double> updates, gl_paints, rest;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const DispatchRecord& r = log[i];
    if (r.depth != 0 || r.type != QEvent::UpdateRequest || r.begin_ns < phase.span.begin_ns || r.begin_ns > phase.span.end_ns)
      continue;
    double gl = 0;
    // Nested paints are logged before their outer event (they end first): look back.
    for (std::size_t j = i; j-- > 0 && log[j].depth > 0 && log[j].begin_ns >= r.begin_ns;)
      if (std::strstr(log[j].receiver_class, "VtkGlWidget")) gl += log[j].duration_ns / 1e6;
    updates.push_back(r.duration_ns / 1e6);
    gl_paints.push_back(gl);
    rest.push_back(r.duration_ns / 1e6 - gl);
  }
  if (!updates.empty()) {
    auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
    std::printf("          %zu window updates: mean %.1f ms, p99 %.1f ms; of which 3D-view paints mean %.1f ms (p99 "
                "%.1f), the rest mean %.1f ms (p99 %.1f)\n",
                updates.size(), mean(updates), quantile(updates, 0.99), mean(gl_paints), quantile(gl_paints, 0.99),
                mean(rest), quantile(rest, 0.99));
  }
  if (!csv) return;
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    if (raw[i] <= 20) continue;
    const DispatchRecord* longest = LongestIn(log, gaps[i]);
    *csv << phase.name << ',' << (gaps[i].begin_ns - phase.span.begin_ns) / 1e6 << ',' << raw[i] << ',' << net[i] << ','
         << (longest ? EventName(longest->type) : "") << ',' << (longest ? longest->receiver_class : "") << ','
         << (longest ? longest->duration_ns / 1e6 : 0.0) << ',' << (longest ? longest->major_faults : 0) << '\n';
  }
}

fs::path SimulateSession(const fs::path& dir, int sentences) {
  sim::SimulationOptions options;
  options.out_dir = dir;
  options.sentences = sentences;
  options.emotions = {core::Emotion::kNeutral, core::Emotion::kHappy};
  options.seed = 7;
  sim::Simulate(options);
  return dir;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  int sentences = 20;
  std::string log_file;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--sentences") && i + 1 < argc) sentences = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--log") && i + 1 < argc) log_file = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--sentences N] [--log FILE.csv]\n", argv[0]);
      return 2;
    }
  }
  viewer::SetDefaultSurfaceFormat();
  LoggingApplication app(argc, argv);
  viewer::SetHeadlessErrors(true);
  const fs::path dir = fs::temp_directory_path() / ("facecap-bench-stalls-" + std::to_string(::getpid()));
  std::printf("simulating a session (%d sentences × neutral, happy)...\n", sentences);
  const fs::path source = SimulateSession(dir / "source", sentences);
  const fs::path target = dir / "recorded";
  fs::create_directories(target);
  for (const char* file : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(source / file, target / file);

  acq::qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;
  tracker_options.loop = true;
  acq::qtm::EmulatedTracker tracker(acq::qtm::EmulatedTracker::LoadSessionTakes(source), tracker_options);
  tracker.Start();

  viewer::MainWindow window;
  window.resize(1280, 800);
  window.show();
  Pump(500);

  // One probe per CPU: a vCPU paused under the UI thread or under the renderer's threads stalls
  // the UI as much as a pause of the whole machine.
  std::vector<std::unique_ptr<PauseProbe>> probes;
  const int cpus = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  for (int cpu = 0; cpu < cpus; ++cpu) probes.push_back(std::make_unique<PauseProbe>(cpu));
  std::vector<std::int64_t> ticks;
  ticks.reserve(1 << 20);
  QTimer meter;
  meter.setTimerType(Qt::PreciseTimer);
  meter.setInterval(5);
  QObject::connect(&meter, &QTimer::timeout, [&] { ticks.push_back(NowNs()); });
  meter.start();
  app.StartLogging();
  std::vector<Phase> phases;
  auto run_phase = [&](const std::string& name, const std::function<bool()>& body) {
    Phase phase{name, {NowNs(), 0}};
    const double steal_before = StealMs();
    const bool ok = body();
    phase.span.end_ns = NowNs();
    phase.steal_ms = StealMs() - steal_before;
    phases.push_back(phase);
    if (!ok) std::fprintf(stderr, "%s failed: %s\n", name.c_str(), qUtf8Printable(viewer::TakeRecentErrors().join("; ")));
    return ok;
  };
  const int ms = static_cast<int>(seconds * 1000);

  run_phase("idle", [&] {
    Pump(ms);
    return true;
  });

  viewer::StudioContext* context = window.context();
  context->OpenSession(target);
  window.ShowPanel("recording");
  viewer::RecordingPanel* recording = window.recording();
  recording->SetEmotion("happy");
  recording->url_box()->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker.port()));
  bool streaming = false, finished = false;
  QObject::connect(recording->worker(), &viewer::RecordingWorker::Streaming, [&] { streaming = true; });
  QObject::connect(recording->worker(), &viewer::RecordingWorker::TakeFinished, [&] { finished = true; });
  if (!recording->ConnectSource() || !Wait([&] { return streaming; }, 15000)) {
    std::fprintf(stderr, "no stream from the emulated tracker: %s\n", qUtf8Printable(viewer::TakeRecentErrors().join("; ")));
    std::error_code ignored;
    fs::remove_all(dir, ignored);
    return 1;
  }
  Pump(500);
  run_phase("recording", [&] {
    if (!recording->StartTake()) return false;
    Pump(ms);
    recording->StopTake();
    return Wait([&] { return finished; }, 15000);
  });
  std::printf("recording: %d live frames drawn\n", recording->live_frames());
  recording->DisconnectSource();
  tracker.Stop();

  context->OpenSession(source);
  window.ShowPanel("prep");
  Pump(300);
  // Prep of the whole session, again until the spell is over (one run of 40 takes is ~0.5 s).
  int prep_runs = 0;
  run_phase("prep", [&] {
    QElapsedTimer spell;
    spell.start();
    do {
      if (!WaitForJob(window.prep()->Run(), 600000)) return false;
      ++prep_runs;
    } while (spell.elapsed() < ms);
    return true;
  });
  std::printf("prep: %d runs, the last %zu takes in %.1f s\n", prep_runs, window.prep()->last_report().takes.size(),
              window.prep()->last_report().seconds);

  window.ShowPanel("training");
  viewer::TrainingPanel* training = window.training();
  Wait([&] { return training->corpus_emotions().size() == 2; }, 10000);
  training->components_box()->setValue(10);
  training->iterations_box()->setValue(40);
  Pump(300);
  run_phase("training", [&] { return WaitForJob(training->Train(), 600000); });
  std::printf("training: %d iteration events\n", training->events_received());
  meter.stop();

  std::vector<Interval> all_late;
  std::size_t over10 = 0;
  for (auto& probe : probes)
    for (const Interval& late : probe->Stop()) {
      all_late.push_back(late);
      over10 += late.end_ns - late.begin_ns > 10000000;
    }
  const std::vector<Interval> pauses = Union(all_late);
  std::printf("\npause probes on %d CPUs (%s priority, %s): %zu wake-ups more than 2 ms late, %zu more than 10 ms\n",
              cpus, probes[0]->realtime() ? "real-time SCHED_FIFO" : "normal",
              probes[0]->pinned() ? "pinned" : "not pinned", all_late.size(), over10);
  std::ofstream csv;
  if (!log_file.empty()) {
    csv.open(log_file);
    csv << "phase,at_ms,gap_ms,gap_net_of_pauses_ms,longest_event,receiver,event_ms,event_major_faults\n";
  }
  for (const Phase& phase : phases) Report(phase, ticks, pauses, app.log(), csv.is_open() ? &csv : nullptr);
  window.close();
  std::error_code ignored;
  fs::remove_all(dir, ignored);
  return 0;
}
