// fpctool's progress bar: percent, rate and time left on stderr, redrawn in place, when stderr
// is a terminal; nothing at all otherwise (pipes and log files stay clean) or with -q.
#pragma once

#include <fpc/config.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <ostream>
#include <streambuf>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// Work split into slots (one per frame of a sequence, or one for a single run), each with its
/// own done and total units. Thread safe: parallel frames update their own slots.
class Progress {
public:
    /// `unit` names what the rate counts ("rows", "frames"); every slot starts with
    /// `slot_total` units to do.
    Progress(bool enabled, std::string unit, size_t slots, double slot_total);
    /// Ends the bar's line if one was drawn.
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    /// Whether stderr is a terminal, and so whether a bar may be drawn.
    static bool stderr_is_terminal();

    /// Sets slot `slot` to `done` of `total` units and redraws (at most ten times a second,
    /// and always when all the work is done, or when `running`, the name of what is at work,
    /// changes; it is shown after the time).
    void update(size_t slot, double done, double total, const std::string& running = "");

    /// Runs `print`, which writes whole lines to stdout or stderr, with the bar taken off its
    /// line and drawn again below them: text printed while frames run never lands inside the bar.
    void print_above(const std::function<void()>& print);

private:
    using Clock = std::chrono::steady_clock;
    bool all_done() const;
    void draw(bool final);

    bool m_enabled;
    std::string m_unit;
    std::vector<double> m_done;
    std::vector<double> m_total;
    Clock::time_point m_start = Clock::now();
    Clock::time_point m_last_draw;
    bool m_drawn = false;
    std::string m_running;
    std::mutex m_mutex;
};

/// A stream of text for stdout that a running line prints while its bar is drawn: each
/// complete line goes out through Progress::print_above, the rest when the stream is destroyed.
class TextAboveProgress : public std::ostream {
public:
    explicit TextAboveProgress(Progress& progress);
    ~TextAboveProgress() override;

private:
    class Lines : public std::streambuf {
    public:
        explicit Lines(Progress& progress) : m_progress(progress) {}
        void print_pending();

    protected:
        int_type overflow(int_type c) override;
        std::streamsize xsputn(const char* text, std::streamsize n) override;

    private:
        Progress& m_progress;
        std::string m_pending;
    };
    Lines m_lines;
};

} // namespace oiio
FPC_NAMESPACE_END
