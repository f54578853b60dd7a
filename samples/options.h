// fpc_samples::OptionParser: the command line of every sample program.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace fpc_samples {

/// Options of the form `--name VALUE` (or `-o VALUE`) and flags `--name`, each bound to a
/// variable whose value before parsing is the default that --help shows. Errors throw
/// fpc::Error(InvalidArgument) with a one-line message naming the option and the bad value.
class OptionParser {
public:
    OptionParser(std::string program, std::string summary);

    /// Integers are non-negative: 0 <= lo <= hi.
    void add_int(const char* name, const char* meta, int* value, int lo, int hi, const char* help);
    void add_uint64(const char* name, const char* meta, uint64_t* value, uint64_t lo, uint64_t hi,
                    const char* help);
    void add_double(const char* name, const char* meta, double* value, double lo, double hi,
                    const char* help);
    void add_string(const char* name, const char* meta, std::string* value, const char* help);
    /// A word out of `choices`.
    void add_choice(const char* name, std::string* value, std::vector<std::string> choices,
                    const char* help);
    void add_flag(const char* name, bool* value, const char* help);

    /// Parses `args` (without the program name) into the bound variables. Returns false when
    /// --help was asked for; the caller then prints help().
    bool parse(const std::vector<std::string>& args);
    bool parse(int argc, const char* const* argv);

    std::string help() const;
    const std::string& program() const { return m_program; }

private:
    struct Option {
        std::string name;
        std::string meta; ///< empty for a flag
        std::string help;
        std::string default_text;
        std::function<void(const std::string&)> set;
    };
    const Option* find(const std::string& name) const;

    std::string m_program;
    std::string m_summary;
    std::vector<Option> m_options;
};

/// A number as the user would write it ("0.5", "1e+06").
std::string number_text(double value);

} // namespace fpc_samples
