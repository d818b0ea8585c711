#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "synthrl/core/error.hpp"
#include "synthrl/io/json_reader.hpp"
#include "synthrl/io/json_writer.hpp"

using namespace synthrl;

namespace {
JsonValue parse(const std::string& text) { return JsonValue::parse(text, "test", "text"); }
}  // namespace

TEST_CASE("JsonValue: reads back what JsonObject writes", "[io][json]") {
  JsonObject o;
  o.set("algorithm", "cql")
      .set("seed", std::uint64_t{18446744073709551615ULL})
      .set("lr", 3e-4)
      .set("safe_q", true)
      .set("env", "a \"quoted\" name\n\xc3\xa9")
      .set("updates", std::int64_t{-5});
  o.raw("critic_hidden", "[256, 256]");
  for (const std::string& text : {o.dump(), o.dump(2)}) {
    const JsonValue v = parse(text);
    REQUIRE(v.is_object());
    CHECK(v.find("algorithm")->get<std::string>("t", "w") == "cql");
    CHECK(v.find("seed")->get<std::uint64_t>("t", "w") == 18446744073709551615ULL);
    CHECK(v.find("lr")->get<double>("t", "w") == 3e-4);
    CHECK(v.find("safe_q")->get<bool>("t", "w"));
    CHECK(v.find("env")->get<std::string>("t", "w") == "a \"quoted\" name\n\xc3\xa9");
    CHECK(v.find("updates")->get<std::int64_t>("t", "w") == -5);
    CHECK(v.find("critic_hidden")->get<std::vector<double>>("t", "w") ==
          std::vector<double>{256, 256});
    CHECK_FALSE(v.contains("missing"));
  }
}

TEST_CASE("JsonValue: escapes, nesting and repeated keys", "[io][json]") {
  const JsonValue v =
      parse(R"( {"s": "\u00e9\ud83d\ude00\/\t", "a": [1, [2, {}], null], "k": 1, "k": 2} )");
  CHECK(v.find("s")->get<std::string>("t", "w") == "\xc3\xa9\xf0\x9f\x98\x80/\t");
  CHECK(v.find("a")->type() == JsonValue::Type::kArray);
  CHECK(v.find("k")->get<int>("t", "w") == 2);
  CHECK(parse("2.5e1").get<int>("t", "w") == 25);
}

TEST_CASE("JsonValue: refuses what is not JSON, naming it", "[io][json]") {
  for (const std::string& bad :
       std::vector<std::string>{"",
                                "{",
                                "{\"a\" 1}",
                                "{\"a\": 1,}",
                                "[1,]",
                                "01",
                                "1.",
                                "-",
                                "+1",
                                ".5",
                                "1e",
                                "tru",
                                "{\"a\": 1} x",
                                "\"\x01\"",
                                "\"\\x\"",
                                "\"\\ud800\"",
                                "\"\\udc00\"",
                                "\"\xc3\"",
                                "\"\xc0\xaf\"",
                                "\"\xed\xa0\x80\"",
                                "\"\xff\"",
                                "{'a': 1}",
                                "nan",
                                std::string(300, '[') + std::string(300, ']')}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH(parse(bad), "test: text is not JSON");
    CHECK_THROWS_AS(parse(bad), DataError);
  }
}

TEST_CASE("JsonValue: a value of another type is a DataError naming it", "[io][json]") {
  const JsonValue v = parse(R"({"n": 1.5, "s": "x", "big": 1e30, "neg": -1})");
  CHECK_THROWS_WITH(v.find("s")->get<double>("where", "entry 's'"),
                    "where: entry 's' is not a number");
  CHECK_THROWS_AS(v.find("n")->get<std::string>("where", "entry 'n'"), DataError);
  CHECK_THROWS_AS(v.find("big")->get<std::int64_t>("where", "entry 'big'"), DataError);
  CHECK_THROWS_AS(v.find("neg")->get<std::uint64_t>("where", "entry 'neg'"), DataError);
  CHECK_THROWS_AS(v.find("n")->get<std::vector<double>>("where", "entry 'n'"), DataError);
}
