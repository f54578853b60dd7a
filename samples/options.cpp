#include "options.h"

#include <fpc/error.h>

#include <cstdio>
#include <cstdlib>
#include <utility>

namespace fpc_samples {

namespace {

[[noreturn]] void bad_argument(const std::string& message)
{
    throw fpc::Error(fpc::ErrorCode::InvalidArgument, message);
}

[[noreturn]] void bad_value(const std::string& option, const std::string& text,
                            const std::string& expected)
{
    bad_argument("option \"" + option + "\": \"" + text + "\" is not " + expected);
}

uint64_t parse_unsigned(const std::string& option, const std::string& text, uint64_t lo,
                        uint64_t hi)
{
    const std::string expected =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    char* end = nullptr;
    const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || text[0] == '-' || text[0] == '+' || value < lo ||
        value > hi)
        bad_value(option, text, expected);
    return value;
}

} // namespace

std::string number_text(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

OptionParser::OptionParser(std::string program, std::string summary)
    : m_program(std::move(program)), m_summary(std::move(summary))
{
}

void OptionParser::add_int(const char* name, const char* meta, int* value, int lo, int hi,
                           const char* help)
{
    const std::string option = name;
    m_options.push_back({name, meta, help, std::to_string(*value), [=](const std::string& text) {
                             *value = int(parse_unsigned(option, text, uint64_t(lo), uint64_t(hi)));
                         }});
}

void OptionParser::add_uint64(const char* name, const char* meta, uint64_t* value, uint64_t lo,
                              uint64_t hi, const char* help)
{
    const std::string option = name;
    m_options.push_back({name, meta, help, std::to_string(*value), [=](const std::string& text) {
                             *value = parse_unsigned(option, text, lo, hi);
                         }});
}

void OptionParser::add_double(const char* name, const char* meta, double* value, double lo,
                              double hi, const char* help)
{
    const std::string option = name;
    m_options.push_back({name, meta, help, number_text(*value), [=](const std::string& text) {
                             char* end = nullptr;
                             const double parsed = std::strtod(text.c_str(), &end);
                             if (text.empty() || *end != '\0' || !(parsed >= lo && parsed <= hi))
                                 bad_value(option, text,
                                           "a number in [" + number_text(lo) + ", " +
                                               number_text(hi) + "]");
                             *value = parsed;
                         }});
}

void OptionParser::add_string(const char* name, const char* meta, std::string* value,
                              const char* help)
{
    const std::string option = name;
    m_options.push_back({name, meta, help, *value, [=](const std::string& text) {
                             if (text.empty())
                                 bad_argument("option \"" + option + "\" needs a non-empty value");
                             *value = text;
                         }});
}

void OptionParser::add_choice(const char* name, std::string* value,
                              std::vector<std::string> choices, const char* help)
{
    std::string meta;
    for (const std::string& choice : choices)
        meta += (meta.empty() ? "" : "|") + choice;
    const std::string option = name;
    m_options.push_back({name, meta, help, *value, [=](const std::string& text) {
                             for (const std::string& choice : choices)
                                 if (text == choice) {
                                     *value = text;
                                     return;
                                 }
                             bad_value(option, text, "one of " + meta);
                         }});
}

void OptionParser::add_flag(const char* name, bool* value, const char* help)
{
    m_options.push_back({name, "", help, "", [=](const std::string&) { *value = true; }});
}

const OptionParser::Option* OptionParser::find(const std::string& name) const
{
    for (const Option& option : m_options)
        if (option.name == name)
            return &option;
    return nullptr;
}

bool OptionParser::parse(const std::vector<std::string>& args)
{
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg == "--help" || arg == "-h")
            return false;
        const Option* option = find(arg);
        if (!option)
            bad_argument("unknown argument \"" + arg + "\" (see --help)");
        if (option->meta.empty()) {
            option->set("");
            continue;
        }
        if (i + 1 >= args.size())
            bad_argument("option \"" + arg + "\" needs a value");
        option->set(args[++i]);
    }
    return true;
}

bool OptionParser::parse(int argc, const char* const* argv)
{
    return parse(std::vector<std::string>(argv + 1, argv + argc));
}

std::string OptionParser::help() const
{
    constexpr size_t kIndent = 26;
    constexpr size_t kWidth = 100;
    std::string text = "usage: " + m_program + " [options]\n\n" + m_summary + "\n\noptions:\n";
    for (const Option& option : m_options) {
        std::string line = "  " + option.name + (option.meta.empty() ? "" : " " + option.meta);
        line += line.size() < kIndent ? std::string(kIndent - line.size(), ' ')
                                      : "\n" + std::string(kIndent, ' ');
        std::string words = option.help;
        if (!option.meta.empty() && !option.default_text.empty())
            words += " (default " + option.default_text + ")";
        // Word-wrapped at kWidth, continuation lines under the first.
        size_t column = line.size() - line.rfind('\n') - 1;
        for (size_t start = 0; start < words.size();) {
            size_t end = words.find(' ', start);
            if (end == std::string::npos)
                end = words.size();
            const std::string word = words.substr(start, end - start);
            if (column > kIndent && column + 1 + word.size() > kWidth) {
                line += "\n" + std::string(kIndent, ' ');
                column = kIndent;
            } else if (column > kIndent) {
                line += ' ';
                ++column;
            }
            line += word;
            column += word.size();
            start = end + 1;
        }
        text += line + "\n";
    }
    text += "  --help                  this text\n";
    return text;
}

} // namespace fpc_samples
