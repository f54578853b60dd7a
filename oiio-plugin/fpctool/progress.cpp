#include "progress_pvt.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

constexpr int k_bar_width = 30;
constexpr std::chrono::milliseconds k_redraw_interval{100};

std::string clock_text(double seconds)
{
    const long s = std::lround(std::max(0.0, seconds));
    char text[32];
    if (s >= 3600)
        std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else
        std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
    return text;
}

std::string rate_text(double per_second, const std::string& unit)
{
    char text[64];
    if (per_second >= 1e6)
        std::snprintf(text, sizeof text, "%.1fM %s/s", per_second / 1e6, unit.c_str());
    else if (per_second >= 1e4)
        std::snprintf(text, sizeof text, "%.1fk %s/s", per_second / 1e3, unit.c_str());
    else
        std::snprintf(text, sizeof text, "%.1f %s/s", per_second, unit.c_str());
    return text;
}

} // namespace

Progress::Progress(bool enabled, std::string unit, size_t slots, double slot_total)
    : m_enabled(enabled), m_unit(std::move(unit)), m_done(slots, 0.0), m_total(slots, slot_total)
{
}

Progress::~Progress()
{
    if (m_drawn)
        std::fputs("\n", stderr);
}

bool Progress::stderr_is_terminal()
{
    return ::isatty(STDERR_FILENO) == 1;
}

void Progress::update(size_t slot, double done, double total, const std::string& running)
{
    if (!m_enabled)
        return;
    std::lock_guard<std::mutex> lock(m_mutex);
    m_done[slot] = done;
    m_total[slot] = total;
    const bool final = all_done();
    // A command that starts must show at once: it may hold the line for a long while.
    const bool news = running != m_running;
    m_running = running;
    if (!final && !news && m_drawn && Clock::now() - m_last_draw < k_redraw_interval)
        return;
    draw(final);
}

bool Progress::all_done() const
{
    const double done = std::accumulate(m_done.begin(), m_done.end(), 0.0);
    const double total = std::accumulate(m_total.begin(), m_total.end(), 0.0);
    return total > 0 && done >= total;
}

void Progress::print_above(const std::function<void()>& print)
{
    if (!m_enabled) {
        print();
        return;
    }
    std::lock_guard<std::mutex> lock(m_mutex);
    if (m_drawn) {
        std::fputs("\r\033[K", stderr);
        std::fflush(stderr);
    }
    print();
    std::fflush(stdout);
    if (m_drawn)
        draw(all_done());
}

void Progress::draw(bool final)
{
    const double done = std::accumulate(m_done.begin(), m_done.end(), 0.0);
    const double total = std::accumulate(m_total.begin(), m_total.end(), 0.0);
    const double fraction = total > 0 ? std::clamp(done / total, 0.0, 1.0) : 0.0;
    const double elapsed = std::chrono::duration<double>(Clock::now() - m_start).count();
    const int filled = int(fraction * k_bar_width);
    std::string bar = "[" + std::string(size_t(filled), '#') +
                      std::string(size_t(k_bar_width - filled), '-') + "]";
    char percent[16];
    std::snprintf(percent, sizeof percent, "%3d%%", int(fraction * 100));
    std::string line = "\r" + bar + " " + percent;
    if (elapsed > 0 && done > 0) {
        line += "  " + rate_text(done / elapsed, m_unit);
        line += final ? "  took " + clock_text(elapsed)
                      : "  ETA " + clock_text(elapsed * (1 - fraction) / fraction);
    }
    if (!final && !m_running.empty())
        line += "  " + m_running;
    line += "\033[K"; // clears what a longer earlier line left
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
    m_drawn = true;
    m_last_draw = Clock::now();
}

TextAboveProgress::TextAboveProgress(Progress& progress) : std::ostream(nullptr), m_lines(progress)
{
    rdbuf(&m_lines);
}

TextAboveProgress::~TextAboveProgress()
{
    m_lines.print_pending();
}

void TextAboveProgress::Lines::print_pending()
{
    if (m_pending.empty())
        return;
    m_progress.print_above([this] { std::fwrite(m_pending.data(), 1, m_pending.size(), stdout); });
    m_pending.clear();
}

TextAboveProgress::Lines::int_type TextAboveProgress::Lines::overflow(int_type c)
{
    if (traits_type::eq_int_type(c, traits_type::eof()))
        return traits_type::not_eof(c);
    m_pending += traits_type::to_char_type(c);
    if (c == '\n')
        print_pending();
    return c;
}

std::streamsize TextAboveProgress::Lines::xsputn(const char* text, std::streamsize n)
{
    m_pending.append(text, size_t(n));
    const size_t last_newline = m_pending.rfind('\n');
    if (last_newline != std::string::npos) {
        // The whole lines go now; an unfinished line waits for its end.
        std::string rest = m_pending.substr(last_newline + 1);
        m_pending.resize(last_newline + 1);
        print_pending();
        m_pending = std::move(rest);
    }
    return n;
}

} // namespace oiio
FPC_NAMESPACE_END
