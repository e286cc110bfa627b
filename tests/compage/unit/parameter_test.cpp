// Parameter parsing of every type, constraints and their messages, format_value round trips,
// and typed access through ParameterSet.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <limits>
#include <string>

#include "compage/error.hpp"
#include "compage/parameter.hpp"
#include "test_support.hpp"

namespace {

using compage::Duration;
using compage::Parameter;
using compage::Value;
using compage_test::error_message;
using testing::HasSubstr;
using namespace std::chrono_literals;

template <class T>
T parsed(const Parameter& p, std::string_view text) {
  const Value v = p.parse(text);
  const T* typed = std::get_if<T>(&v);
  if (typed == nullptr) {
    ADD_FAILURE() << "'" << text << "' parsed to another type";
    return T{};
  }
  return *typed;
}

// ---- booleans ---------------------------------------------------------------------------

TEST(ParameterBoolean, EverySpellingOfTrue) {
  const auto p = Parameter::boolean("flag", false, "");
  for (const char* text : {"true", "yes", "on", "1", "TRUE", "Yes", "On", "  true  "}) {
    EXPECT_TRUE(parsed<bool>(p, text)) << text;
  }
}

TEST(ParameterBoolean, EverySpellingOfFalse) {
  const auto p = Parameter::boolean("flag", true, "");
  for (const char* text : {"false", "no", "off", "0", "FALSE", "No", "OFF"}) {
    EXPECT_FALSE(parsed<bool>(p, text)) << text;
  }
}

TEST(ParameterBoolean, OtherWordsAreRejectedWithTheSpellingsListed) {
  const auto p = Parameter::boolean("flag", true, "");
  for (const char* text : {"maybe", "2", "", "truee", "y"}) {
    const std::string message = error_message([&] { (void)p.parse(text); });
    EXPECT_THAT(message, HasSubstr("is not a boolean")) << text;
    EXPECT_THAT(message, HasSubstr("true/false, yes/no, on/off or 1/0")) << text;
  }
}

// ---- integers ---------------------------------------------------------------------------

TEST(ParameterInteger, DecimalHexAndSigns) {
  const auto p = Parameter::integer("n", 0, "");
  EXPECT_EQ(parsed<std::int64_t>(p, "42"), 42);
  EXPECT_EQ(parsed<std::int64_t>(p, " 42 "), 42);
  EXPECT_EQ(parsed<std::int64_t>(p, "+7"), 7);
  EXPECT_EQ(parsed<std::int64_t>(p, "-13"), -13);
  EXPECT_EQ(parsed<std::int64_t>(p, "0"), 0);
  EXPECT_EQ(parsed<std::int64_t>(p, "0x1F"), 31);
  EXPECT_EQ(parsed<std::int64_t>(p, "0XfF"), 255);
  EXPECT_EQ(parsed<std::int64_t>(p, "-0x10"), -16);
}

TEST(ParameterInteger, LimitsOfSixtyFourBits) {
  const auto p = Parameter::integer("n", 0, "");
  EXPECT_EQ(parsed<std::int64_t>(p, "9223372036854775807"), std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(parsed<std::int64_t>(p, "-9223372036854775808"), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(parsed<std::int64_t>(p, "0x7fffffffffffffff"), std::numeric_limits<std::int64_t>::max());
}

TEST(ParameterInteger, OverflowIsReportedAsOutOfRange) {
  const auto p = Parameter::integer("n", 0, "");
  for (const char* text : {"9223372036854775808", "-9223372036854775809", "99999999999999999999999",
                           "0xffffffffffffffff", "0x10000000000000000"}) {
    EXPECT_THAT(error_message([&] { (void)p.parse(text); }), HasSubstr("out of range of a 64-bit integer")) << text;
  }
}

TEST(ParameterInteger, GarbageIsNotAnInteger) {
  const auto p = Parameter::integer("n", 0, "");
  for (const char* text : {"", "abc", "12abc", "1.5", "1e3", "--5", "0x", "0xg", "1 2", "+", "-", "1_000"}) {
    const std::string message = error_message([&] { (void)p.parse(text); });
    EXPECT_THAT(message, HasSubstr("is not an integer")) << text;
  }
  EXPECT_THAT(error_message([&] { (void)p.parse("12abc"); }), HasSubstr("'12abc'"));
}

// ---- reals ------------------------------------------------------------------------------

TEST(ParameterReal, Forms) {
  const auto p = Parameter::real("x", 0, "");
  EXPECT_DOUBLE_EQ(parsed<double>(p, "1.5"), 1.5);
  EXPECT_DOUBLE_EQ(parsed<double>(p, "-2.25"), -2.25);
  EXPECT_DOUBLE_EQ(parsed<double>(p, "+3"), 3.0);
  EXPECT_DOUBLE_EQ(parsed<double>(p, "1e3"), 1000.0);
  EXPECT_DOUBLE_EQ(parsed<double>(p, "2.5E-3"), 0.0025);
  EXPECT_DOUBLE_EQ(parsed<double>(p, " 7 "), 7.0);
}

TEST(ParameterReal, GarbageAndNonFiniteAreRejected) {
  const auto p = Parameter::real("x", 0, "");
  for (const char* text : {"", "abc", "1.5.2", "1,5", "1.5x", "0x10"}) {
    EXPECT_THAT(error_message([&] { (void)p.parse(text); }), HasSubstr("is not a number")) << text;
  }
  for (const char* text : {"inf", "-inf", "nan"}) {
    EXPECT_THAT(error_message([&] { (void)p.parse(text); }), HasSubstr("is not a finite number")) << text;
  }
}

// ---- strings ----------------------------------------------------------------------------

TEST(ParameterString, QuotesAreRemovedAndKeepSpaces) {
  const auto p = Parameter::string("s", "", "");
  EXPECT_EQ(parsed<std::string>(p, "plain"), "plain");
  EXPECT_EQ(parsed<std::string>(p, "  padded  "), "padded");
  EXPECT_EQ(parsed<std::string>(p, "\"  spaced  \""), "  spaced  ");
  EXPECT_EQ(parsed<std::string>(p, "\"\""), "");
  EXPECT_EQ(parsed<std::string>(p, ""), "");
  EXPECT_EQ(parsed<std::string>(p, "two words"), "two words");
  EXPECT_EQ(parsed<std::string>(p, "say \"hi\""), "say \"hi\"");  // a quote inside is kept
}

TEST(ParameterString, AnUnterminatedQuoteIsRefused) {
  const auto p = Parameter::string("s", "", "");
  EXPECT_EQ(error_message([&] { (void)p.parse("\"demo"); }),
            "\"demo has an unterminated quote (close it with \" at the end of the value)");
  EXPECT_THAT(error_message([&] { (void)p.parse("  \"  "); }), HasSubstr("unterminated quote"));
  const auto list = Parameter::strings("l", {}, "");
  EXPECT_EQ(
      error_message([&] { (void)list.parse("a, \"b"); }),
      "element 2 of the list: \"b has an unterminated quote (close it with \" at the end of the value)");
}

// ---- durations --------------------------------------------------------------------------

TEST(ParameterDuration, EveryUnit) {
  const auto p = Parameter::duration("d", 0s, "");
  EXPECT_EQ(parsed<Duration>(p, "7ns"), 7ns);
  EXPECT_EQ(parsed<Duration>(p, "20us"), 20us);
  EXPECT_EQ(parsed<Duration>(p, "20\xC2\xB5s"), 20us);
  EXPECT_EQ(parsed<Duration>(p, "250ms"), 250ms);
  EXPECT_EQ(parsed<Duration>(p, "3s"), 3s);
  EXPECT_EQ(parsed<Duration>(p, "2min"), 2min);
  EXPECT_EQ(parsed<Duration>(p, "1h"), 1h);
}

TEST(ParameterDuration, FractionsSpacesAndExponents) {
  const auto p = Parameter::duration("d", 0s, "");
  EXPECT_EQ(parsed<Duration>(p, "1.5s"), 1500ms);
  EXPECT_EQ(parsed<Duration>(p, "0.5min"), 30s);
  EXPECT_EQ(parsed<Duration>(p, "10 ms"), 10ms);
  EXPECT_EQ(parsed<Duration>(p, "1e3ms"), 1s);
  EXPECT_EQ(parsed<Duration>(p, "2.5e-3s"), 2500us);
  EXPECT_EQ(parsed<Duration>(p, "0"), 0ns);  // zero needs no unit
  EXPECT_EQ(parsed<Duration>(p, "0s"), 0ns);
}

TEST(ParameterDuration, MissingUnitSaysHowToWriteIt) {
  const auto p = Parameter::duration("d", 0s, "");
  const std::string message = error_message([&] { (void)p.parse("10"); });
  EXPECT_THAT(message, HasSubstr("'10' has no unit"));
  EXPECT_THAT(message, HasSubstr("10ms"));
  EXPECT_THAT(message, HasSubstr("ns, us, ms, s, min, h"));
}

TEST(ParameterDuration, UnknownUnitNegativeAndGarbage) {
  const auto p = Parameter::duration("d", 0s, "");
  EXPECT_THAT(error_message([&] { (void)p.parse("5m"); }), HasSubstr("unknown unit 'm'"));
  EXPECT_THAT(error_message([&] { (void)p.parse("5 hours"); }), HasSubstr("unknown unit 'hours'"));
  EXPECT_THAT(error_message([&] { (void)p.parse("-5ms"); }), HasSubstr("cannot be negative"));
  EXPECT_THAT(error_message([&] { (void)p.parse("ms"); }), HasSubstr("is not a duration"));
  EXPECT_THAT(error_message([&] { (void)p.parse(""); }), HasSubstr("is not a duration"));
  EXPECT_THAT(error_message([&] { (void)p.parse("1.2.3s"); }), HasSubstr("is not a number"));
}

TEST(ParameterDuration, TooLongForSixtyFourBitNanoseconds) {
  const auto p = Parameter::duration("d", 0s, "");
  EXPECT_EQ(parsed<Duration>(p, "100000h"), std::chrono::hours(100000));
  EXPECT_THAT(error_message([&] { (void)p.parse("3000000h"); }), HasSubstr("too long"));
  // 2^63 ns is exactly one past the largest count: it must not wrap to a negative duration.
  EXPECT_THAT(error_message([&] { (void)p.parse("9223372036854775808ns"); }), HasSubstr("too long"));
}

// ---- lists ------------------------------------------------------------------------------

TEST(ParameterList, IntegersRealsStrings) {
  EXPECT_EQ(parsed<compage::IntegerList>(Parameter::integers("l", {}, ""), "1, 2,0x10 , -4"),
            (compage::IntegerList{1, 2, 16, -4}));
  EXPECT_EQ(parsed<compage::RealList>(Parameter::reals("l", {}, ""), "0.5,1e2, -3"), (compage::RealList{0.5, 100, -3}));
  EXPECT_EQ(parsed<compage::StringList>(Parameter::strings("l", {}, ""), "a, b c ,\" d \""),
            (compage::StringList{"a", "b c", " d "}));
}

TEST(ParameterList, EmptyTextIsAnEmptyList) {
  EXPECT_TRUE(parsed<compage::IntegerList>(Parameter::integers("l", {1}, ""), "").empty());
  EXPECT_TRUE(parsed<compage::StringList>(Parameter::strings("l", {"x"}, ""), "   ").empty());
}

TEST(ParameterList, EmptyElementsAreReportedByPosition) {
  const auto p = Parameter::integers("l", {}, "");
  EXPECT_THAT(error_message([&] { (void)p.parse("1,,2"); }), HasSubstr("element 2 of the list is empty"));
  EXPECT_THAT(error_message([&] { (void)p.parse("1,2,"); }), HasSubstr("element 3 of the list is empty"));
  EXPECT_THAT(error_message([&] { (void)p.parse(",1"); }), HasSubstr("element 1 of the list is empty"));
}

TEST(ParameterList, BadElementIsReportedByPosition) {
  const std::string message = error_message([&] { (void)Parameter::integers("l", {}, "").parse("1, 2, x"); });
  EXPECT_THAT(message, HasSubstr("element 3 of the list"));
  EXPECT_THAT(message, HasSubstr("'x' is not an integer"));
}

TEST(ParameterList, ContinuationLinesReadAsCommas) {
  // inih joins continuation lines with '\n'; a trailing comma before the break is not doubled.
  const auto p = Parameter::integers("l", {}, "");
  EXPECT_EQ(parsed<compage::IntegerList>(p, "1, 2\n3\n4"), (compage::IntegerList{1, 2, 3, 4}));
  EXPECT_EQ(parsed<compage::IntegerList>(p, "1,\n2,\n3"), (compage::IntegerList{1, 2, 3}));
}

// ---- ranges and choices -----------------------------------------------------------------

TEST(ParameterRange, BoundsAreInclusiveAndMessagesShowTheRange) {
  auto p = Parameter::integer("n", 5, "").range(0, 100);
  EXPECT_EQ(parsed<std::int64_t>(p, "0"), 0);
  EXPECT_EQ(parsed<std::int64_t>(p, "100"), 100);
  EXPECT_EQ(error_message([&] { (void)p.parse("101"); }), "101 is above the maximum 100 (range 0..100)");
  EXPECT_EQ(error_message([&] { (void)p.parse("-1"); }), "-1 is below the minimum 0 (range 0..100)");
}

TEST(ParameterRange, OneSidedBounds) {
  EXPECT_EQ(error_message([&] { (void)Parameter::real("x", 0, "").min(0.5).parse("0.25"); }),
            "0.25 is below the minimum 0.5");
  EXPECT_EQ(error_message([&] { (void)Parameter::real("x", 0, "").max(2).parse("2.5"); }),
            "2.5 is above the maximum 2");
}

TEST(ParameterRange, DurationBoundsAreSecondsShownWithUnits) {
  const auto p = Parameter::duration("d", 1s, "").range(0.001, 10);
  EXPECT_EQ(parsed<Duration>(p, "1ms"), 1ms);
  EXPECT_EQ(parsed<Duration>(p, "10s"), 10s);
  EXPECT_EQ(error_message([&] { (void)p.parse("500us"); }), "500us is below the minimum 1ms (range 1ms..10s)");
  EXPECT_EQ(error_message([&] { (void)p.parse("11s"); }), "11s is above the maximum 10s (range 1ms..10s)");
}

TEST(ParameterRange, AppliesToEveryListElement) {
  const auto p = Parameter::integers("l", {}, "").range(0, 3);
  EXPECT_EQ(parsed<compage::IntegerList>(p, "0, 3"), (compage::IntegerList{0, 3}));
  EXPECT_THAT(error_message([&] { (void)p.parse("1, 4"); }), HasSubstr("4 is above the maximum 3"));
  const auto r = Parameter::reals("l", {}, "").min(0);
  EXPECT_THAT(error_message([&] { (void)r.parse("1, -0.5"); }), HasSubstr("-0.5 is below the minimum 0"));
}

TEST(ParameterChoices, AcceptedRejectedAndSuggested) {
  const auto p = Parameter::string("mode", "fast", "").choices({"fast", "exact"});
  EXPECT_EQ(parsed<std::string>(p, "exact"), "exact");
  EXPECT_EQ(parsed<std::string>(p, "\"fast\""), "fast");
  EXPECT_EQ(error_message([&] { (void)p.parse("exakt"); }), "'exakt' is not one of: fast, exact (did you mean 'exact'?)");
  EXPECT_EQ(error_message([&] { (void)p.parse("turbo"); }), "'turbo' is not one of: fast, exact");
  const auto l = Parameter::strings("tags", {}, "").choices({"a", "b"});
  EXPECT_EQ(parsed<compage::StringList>(l, "a, b, a"), (compage::StringList{"a", "b", "a"}));
  EXPECT_THAT(error_message([&] { (void)l.parse("a, z"); }), HasSubstr("'z' is not one of: a, b"));
}

TEST(ParameterChoices, ChoicesAreCaseSensitive) {
  const auto p = Parameter::string("mode", "fast", "").choices({"fast", "exact"});
  EXPECT_THAT(error_message([&] { (void)p.parse("FAST"); }), HasSubstr("(did you mean 'fast'?)"));
}

TEST(ParameterCheck, ChecksValuesDirectly) {
  const auto p = Parameter::integer("n", 0, "").range(1, 2);
  EXPECT_NO_THROW(p.check(Value(std::int64_t{2})));
  EXPECT_THROW(p.check(Value(std::int64_t{3})), compage::Error);
}

TEST(ParameterDeclaration, AccessorsAndSummary) {
  const auto p = Parameter::integer("count", 5, "how many").range(0, 100).required();
  EXPECT_EQ(p.name(), "count");
  EXPECT_EQ(p.type(), compage::ParameterType::integer);
  EXPECT_EQ(std::get<std::int64_t>(p.default_value()), 5);
  EXPECT_EQ(p.description(), "how many");
  EXPECT_EQ(p.lower(), 0.0);
  EXPECT_EQ(p.upper(), 100.0);
  EXPECT_TRUE(p.is_required());
  EXPECT_EQ(p.constraint_summary(), "integer, 0..100, required");
  EXPECT_EQ(Parameter::string("m", "", "").choices({"a", "b"}).constraint_summary(), "string, one of: a, b");
  EXPECT_EQ(Parameter::real("x", 0, "").min(1).constraint_summary(), "real, >= 1");
  EXPECT_EQ(Parameter::duration("d", 0s, "").max(2).constraint_summary(), "duration, <= 2s");
  EXPECT_STREQ(compage::to_string(compage::ParameterType::string_list), "string list");
}

// ---- format_value -----------------------------------------------------------------------

TEST(FormatValue, Spellings) {
  EXPECT_EQ(compage::format_value(true), "true");
  EXPECT_EQ(compage::format_value(false), "false");
  EXPECT_EQ(compage::format_value(std::int64_t{-42}), "-42");
  EXPECT_EQ(compage::format_value(0.5), "0.5");
  EXPECT_EQ(compage::format_value(std::string("plain")), "plain");
  EXPECT_EQ(compage::format_value(std::string("")), "\"\"");
  EXPECT_EQ(compage::format_value(std::string(" padded")), "\" padded\"");
  EXPECT_EQ(compage::format_value(Duration(250ms)), "250ms");
  EXPECT_EQ(compage::format_value(Duration(90s)), "90s");
  EXPECT_EQ(compage::format_value(Duration(2min)), "2min");
  EXPECT_EQ(compage::format_value(Duration(3h)), "3h");
  EXPECT_EQ(compage::format_value(Duration(1500ns)), "1500ns");
  EXPECT_EQ(compage::format_value(Duration(0)), "0s");
  EXPECT_EQ(compage::format_value(compage::IntegerList{1, 2, 3}), "1, 2, 3");
  EXPECT_EQ(compage::format_value(compage::IntegerList{}), "");
  EXPECT_EQ(compage::format_value(compage::StringList{"a", "b c"}), "a, b c");
}

struct RoundTrip {
  Parameter parameter;
  Value value;
};

TEST(FormatValue, ParseOfFormatGivesTheValueBack) {
  const std::vector<RoundTrip> cases = {
      {Parameter::boolean("b", false, ""), true},
      {Parameter::boolean("b", false, ""), false},
      {Parameter::integer("i", 0, ""), std::int64_t{0}},
      {Parameter::integer("i", 0, ""), std::numeric_limits<std::int64_t>::min()},
      {Parameter::integer("i", 0, ""), std::numeric_limits<std::int64_t>::max()},
      {Parameter::real("r", 0, ""), 0.1},
      {Parameter::real("r", 0, ""), -1e-300},
      {Parameter::real("r", 0, ""), 1.0 / 3.0},
      {Parameter::real("r", 0, ""), 6.02214076e23},
      {Parameter::string("s", "", ""), std::string("text")},
      {Parameter::string("s", "", ""), std::string("")},
      {Parameter::string("s", "", ""), std::string("  both ends  ")},
      {Parameter::string("s", "", ""), std::string("a;b")},
      {Parameter::string("s", "", ""), std::string("#hash")},
      {Parameter::string("s", "", ""), std::string("\"quoted\"")},
      {Parameter::string("s", "", ""), std::string("\"half")},
      {Parameter::string("s", "", ""), std::string("\ttab")},
      {Parameter::duration("d", 0s, ""), Duration(0)},
      {Parameter::duration("d", 0s, ""), Duration(1)},
      {Parameter::duration("d", 0s, ""), Duration(1500us)},
      {Parameter::duration("d", 0s, ""), Duration(7h)},
      {Parameter::duration("d", 0s, ""), Duration(123456789)},
      {Parameter::integers("il", {}, ""), compage::IntegerList{}},
      {Parameter::integers("il", {}, ""), compage::IntegerList{-1, 0, 1}},
      {Parameter::reals("rl", {}, ""), compage::RealList{0.1, 2.5e-7}},
      {Parameter::strings("sl", {}, ""), compage::StringList{"a", "b c", " d"}},
      {Parameter::strings("sl", {}, ""), compage::StringList{}},
  };
  for (const auto& c : cases) {
    const std::string text = compage::format_value(c.value);
    Value back;
    EXPECT_NO_THROW(back = c.parameter.parse(text)) << "'" << text << "'";
    EXPECT_EQ(back, c.value) << "'" << text << "' of parameter " << c.parameter.name();
  }
}

// ---- ParameterSet -----------------------------------------------------------------------

TEST(ParameterSet, TypedAccess) {
  compage::ParameterSet set;
  set.set("n", std::int64_t{300});
  set.set("x", 2.5);
  set.set("d", Duration(1500ms));
  set.set("s", std::string("hi"));
  set.set("l", compage::IntegerList{1, 2});
  EXPECT_EQ(set.get<int>("n"), 300);
  EXPECT_EQ(set.get<std::uint16_t>("n"), 300);
  EXPECT_FLOAT_EQ(set.get<float>("x"), 2.5f);
  EXPECT_EQ(set.get<std::chrono::milliseconds>("d"), 1500ms);
  EXPECT_EQ(set.get<std::chrono::seconds>("d"), 1s);  // duration_cast truncates
  EXPECT_EQ(set.get<std::string>("s"), "hi");
  EXPECT_EQ(set.get<compage::IntegerList>("l"), (compage::IntegerList{1, 2}));
  EXPECT_TRUE(set.contains("n"));
  EXPECT_FALSE(set.contains("m"));
}

TEST(ParameterSet, WrongTypeMissingAndNarrowingAreErrors) {
  compage::ParameterSet set;
  set.set("n", std::int64_t{300});
  set.set("s", std::string("hi"));
  EXPECT_THAT(error_message([&] { (void)set.get<std::string>("n"); }), HasSubstr("parameter 'n' is a"));
  EXPECT_THAT(error_message([&] { (void)set.get<double>("s"); }), HasSubstr("parameter 's' is a string, not a real"));
  EXPECT_THAT(error_message([&] { (void)set.get<int>("missing"); }), HasSubstr("'missing' is not declared"));
  EXPECT_THAT(error_message([&] { (void)set.get<std::int8_t>("n"); }), HasSubstr("parameter 'n' = 300 does not fit"));
}

}  // namespace
