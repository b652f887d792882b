// The OpenAPI 3.0 response validator of openapi_validator.h: YAML into JSON, a check of every
// schema when the document is loaded (so checking a response never meets an unknown keyword),
// then the path, status, media type and schema checks of each response.
#include "server/openapi_validator.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <stdexcept>
#include <tuple>

namespace slv::server {
namespace {

using json = nlohmann::json;
using Problems = std::vector<std::string>;

[[noreturn]] void fail(const std::string& message) {
  throw std::runtime_error("openapi: " + message);
}

// A plain (unquoted) scalar by the YAML 1.2 core schema.
json plain_scalar(const std::string& s) {
  static const std::regex null_re("~|null|Null|NULL|"), true_re("true|True|TRUE"),
      false_re("false|False|FALSE"), int_re("[-+]?[0-9]+"), hex_re("0x[0-9a-fA-F]+"),
      oct_re("0o[0-7]+"), float_re(R"([-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?)"),
      special_re(R"([-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN))");
  if (std::regex_match(s, null_re)) return nullptr;
  if (std::regex_match(s, true_re)) return true;
  if (std::regex_match(s, false_re)) return false;
  try {
    if (std::regex_match(s, int_re)) return std::stoll(s);
    if (std::regex_match(s, hex_re)) return std::stoll(s.substr(2), nullptr, 16);
    if (std::regex_match(s, oct_re)) return std::stoll(s.substr(2), nullptr, 8);
    if (std::regex_match(s, float_re)) return std::stod(s);
  } catch (const std::out_of_range&) {
    fail("the number " + s + " is out of range");
  }
  if (std::regex_match(s, special_re)) fail(s + ": JSON has no infinities or NaN");
  return s;
}

json to_json(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return nullptr;
    case YAML::NodeType::Scalar:
      // yaml-cpp tags a plain scalar "?", a quoted or block one "!".
      if (node.Tag() == "?") return plain_scalar(node.Scalar());
      if (node.Tag() == "!" || node.Tag() == "tag:yaml.org,2002:str") return node.Scalar();
      fail("the YAML tag " + node.Tag() + " is not supported");
    case YAML::NodeType::Sequence: {
      json out = json::array();
      for (const YAML::Node& item : node) out.push_back(to_json(item));
      return out;
    }
    case YAML::NodeType::Map: {
      json out = json::object();
      for (const auto& entry : node) {
        if (!entry.first.IsScalar()) fail("a mapping key is not a scalar");
        const std::string key = entry.first.Scalar();
        if (out.contains(key)) fail("the key '" + key + "' appears twice");
        out[key] = to_json(entry.second);
      }
      return out;
    }
    default:
      fail("an undefined YAML node");
  }
}

std::string escape(const std::string& token) {  // as a JSON pointer token
  std::string out;
  for (char c : token) out += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A member of an object, or an empty object: missing optional parts read as empty.
const json& field(const json& j, const std::string& key) {
  static const json empty = json::object();
  return j.is_object() && j.contains(key) ? j.at(key) : empty;
}

const json& resolve(const json& root, const std::string& ref) {
  if (ref.rfind('#', 0) != 0) fail("$ref '" + ref + "': only local references (#/...) are read");
  try {
    const json::json_pointer pointer(ref.substr(1));
    if (root.contains(pointer)) return root.at(pointer);
  } catch (const json::exception&) {
  }
  fail("$ref '" + ref + "' points nowhere");
}

// Follows $refs (a response or a parameter may be one) to the object they name.
const json& deref(const json& root, const json& node) {
  const json* n = &node;
  for (int hops = 0; n->is_object() && n->contains("$ref"); ++hops) {
    if (hops == 32 || !n->at("$ref").is_string()) fail("a malformed or circular $ref");
    n = &resolve(root, n->at("$ref").get<std::string>());
  }
  return *n;
}

// "/a/{id}" -> {"a", "{id}"}; the path starts with '/'.
std::vector<std::string> segments(const std::string& path) {
  std::vector<std::string> out(1);
  for (size_t i = 1; i < path.size(); ++i)
    if (path[i] == '/')
      out.emplace_back();
    else
      out.back() += path[i];
  return out;
}

bool is_template(const std::string& segment) {
  return segment.size() > 2 && segment.front() == '{' && segment.back() == '}';
}

const std::set<std::string> kMethods = {"get",     "put",  "post",  "delete",
                                        "options", "head", "patch", "trace"};
const std::set<std::string> kAnnotations = {"description", "format", "example", "title"};

// The parameters of an operation by (in, name): the path item's, overridden by the operation's.
using Params = std::map<std::pair<std::string, std::string>, const json*>;
Params parameters(const json& root, const json& item, const json& operation) {
  Params out;
  for (const json* list : {&field(item, "parameters"), &field(operation, "parameters")})
    for (const json& p : *list) {
      const json& param = deref(root, p);
      out[{param.at("in").get<std::string>(), param.at("name").get<std::string>()}] = &param;
    }
  return out;
}

// Throws unless `key` is a supported schema keyword and `v` has the shape it needs.
void check_keyword(const std::string& key, const json& v, const std::string& at) {
  static const std::set<std::string> counts = {"minItems", "maxItems", "minLength", "maxLength"},
                                     flags = {"nullable", "exclusiveMinimum", "exclusiveMaximum"},
                                     lists = {"allOf", "anyOf", "oneOf", "enum", "required"},
                                     types = {"object", "array",   "string",
                                              "number", "integer", "boolean"};
  bool ok = true;
  if (counts.count(key))
    ok = v.is_number_integer() && v.get<long long>() >= 0;
  else if (flags.count(key))
    ok = v.is_boolean();
  else if (lists.count(key))
    ok = v.is_array() && (key == "enum" || !v.empty()) &&
         (key != "required" ||
          std::all_of(v.begin(), v.end(), [](const json& t) { return t.is_string(); }));
  else if (key == "minimum" || key == "maximum")
    ok = v.is_number();
  else if (key == "$ref" || key == "pattern")
    ok = v.is_string();
  else if (key == "type")
    ok = v.is_string() && types.count(v.get<std::string>());
  else if (key == "properties")
    ok = v.is_object();
  else if (key != "items" && key != "additionalProperties" && !kAnnotations.count(key))
    fail(at + ": the keyword is not supported");
  if (!ok) fail(at + ": not a valid " + key);
}

// Throws unless `schema` (at `where`) and all it refers to use only supported keywords, well
// formed; `seen` holds the $refs already linted, so recursive schemas end.
void lint(const json& root, const json& schema, const std::string& where,
          std::set<std::string>& seen) {
  if (!schema.is_object()) fail(where + ": a schema must be an object");
  for (const auto& [key, value] : schema.items()) {
    const std::string at = where + "/" + escape(key);
    check_keyword(key, value, at);
    if (key == "items" || (key == "additionalProperties" && !value.is_boolean()))
      lint(root, value, at, seen);
    if (key == "properties")
      for (const auto& [name, s] : value.items()) lint(root, s, at + "/" + escape(name), seen);
    if (key == "allOf" || key == "anyOf" || key == "oneOf")
      for (size_t i = 0; i < value.size(); ++i)
        lint(root, value[i], at + "/" + std::to_string(i), seen);
  }
  if ((schema.contains("exclusiveMinimum") && !schema.contains("minimum")) ||
      (schema.contains("exclusiveMaximum") && !schema.contains("maximum")))
    fail(where + ": an exclusive bound without its minimum or maximum");
  if (schema.contains("pattern")) try {
      std::regex(schema["pattern"].get<std::string>(), std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      fail(where + "/pattern: " + e.what());
    }
  if (!schema.contains("$ref")) return;
  for (const auto& [key, value] : schema.items())
    if (key != "$ref" && !kAnnotations.count(key))
      fail(where + ": OpenAPI 3.0 ignores '" + key + "' beside $ref");
  const std::string ref = schema["$ref"].get<std::string>();
  if (seen.insert(ref).second) lint(root, resolve(root, ref), ref, seen);
}

std::string brief(const json& value) {
  const std::string text = value.dump();
  return text.size() <= 40 ? text : text.substr(0, 37) + "...";
}

std::string type_of(const json& v) {
  if (v.is_number_integer()) return "integer";
  return v.is_number() ? "number" : v.type_name();  // null, boolean, string, array, object
}

bool has_type(const json& v, const std::string& type) {
  if (type == "integer")
    return v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                     v.get<double>() == std::floor(v.get<double>()));
  return type == "number" ? v.is_number() : type_of(v) == type;
}

size_t code_points(const std::string& s) {
  return size_t(std::count_if(s.begin(), s.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;  // not a UTF-8 continuation byte
  }));
}

// Checks values against linted schemas, adding "<pointer>: <problem>" lines to `out`.
struct SchemaCheck {
  const json& root;
  Problems& out;

  void add(const std::string& pointer, const std::string& problem) {
    out.push_back((pointer.empty() ? std::string("(root)") : pointer) + ": " + problem);
  }

  void check(const json& schema, const json& value, const std::string& pointer) {
    if (schema.contains("$ref"))
      return check(resolve(root, schema["$ref"].get<std::string>()), value, pointer);
    if (value.is_null() && schema.value("nullable", false)) return;
    const std::string type = schema.value("type", "");
    if (!type.empty() && !has_type(value, type))
      return add(pointer, "expected " + type + ", got " + type_of(value));
    const json& options = field(schema, "enum");
    if (schema.contains("enum") &&
        std::find(options.begin(), options.end(), value) == options.end())
      add(pointer, brief(value) + " is not one of " + brief(options));
    if (value.is_object()) check_object(schema, value, pointer);
    if (value.is_array()) check_array(schema, value, pointer);
    if (value.is_string()) check_string(schema, value.get<std::string>(), pointer);
    if (value.is_number()) check_number(schema, value, pointer);
    for (const json& sub : field(schema, "allOf")) check(sub, value, pointer);
    for (const std::string combiner : {"anyOf", "oneOf"}) {
      if (!schema.contains(combiner)) continue;
      size_t passed = 0;
      std::string failures;  // the first problem of each schema that fails
      for (size_t i = 0; i < schema[combiner].size(); ++i) {
        Problems problems;
        SchemaCheck{root, problems}.check(schema[combiner][i], value, pointer);
        passed += problems.empty();
        if (!problems.empty())
          failures += (failures.empty() ? "[" : "; [") + std::to_string(i) + "] " + problems[0];
      }
      if (passed == 0) add(pointer, "matches none of " + combiner + ": " + failures);
      if (passed > 1 && combiner == "oneOf")
        add(pointer, "matches " + std::to_string(passed) + " of oneOf's schemas, not one");
    }
  }

  // `bound` is minItems, maxItems, minLength or maxLength; `size` the value's.
  void check_size(const json& schema, const std::string& bound, size_t size,
                  const std::string& what, const std::string& pointer) {
    if (!schema.contains(bound)) return;
    const size_t limit = schema[bound].get<size_t>();
    if (bound.rfind("min", 0) == 0 ? size < limit : size > limit)
      add(pointer,
          std::to_string(size) + " " + what + ", " + bound + " is " + std::to_string(limit));
  }

  void check_object(const json& schema, const json& value, const std::string& pointer) {
    for (const json& name : field(schema, "required"))
      if (!value.contains(name.get<std::string>()))
        add(pointer, "missing required property '" + name.get<std::string>() + "'");
    const json& properties = field(schema, "properties");
    const json extra = schema.value("additionalProperties", json(true));
    for (const auto& [key, v] : value.items()) {
      const std::string at = pointer + "/" + escape(key);
      if (properties.contains(key))
        check(properties.at(key), v, at);
      else if (extra.is_object())
        check(extra, v, at);
      else if (!extra.get<bool>())
        add(at, "not an allowed property (additionalProperties: false)");
    }
  }

  void check_array(const json& schema, const json& value, const std::string& pointer) {
    check_size(schema, "minItems", value.size(), "items", pointer);
    check_size(schema, "maxItems", value.size(), "items", pointer);
    if (schema.contains("items"))
      for (size_t i = 0; i < value.size(); ++i)
        check(schema["items"], value[i], pointer + "/" + std::to_string(i));
  }

  void check_string(const json& schema, const std::string& s, const std::string& pointer) {
    check_size(schema, "minLength", code_points(s), "characters", pointer);
    check_size(schema, "maxLength", code_points(s), "characters", pointer);
    if (!schema.contains("pattern")) return;
    const std::string pattern = schema["pattern"].get<std::string>();
    if (!std::regex_search(s, std::regex(pattern, std::regex::ECMAScript)))
      add(pointer, brief(s) + " does not match the pattern " + pattern);
  }

  void check_number(const json& schema, const json& value, const std::string& pointer) {
    const double v = value.get<double>();
    for (const std::string bound : {"minimum", "maximum"}) {
      if (!schema.contains(bound)) continue;
      const double limit = schema[bound].get<double>();
      const bool low = bound == "minimum";
      const bool exclusive = schema.value(low ? "exclusiveMinimum" : "exclusiveMaximum", false);
      if (low ? (v < limit || (exclusive && v == limit)) : (v > limit || (exclusive && v == limit)))
        add(pointer, value.dump() + " is out of range: " + (exclusive ? "exclusive " : "") + bound +
                         " " + schema[bound].dump());
    }
  }
};

}  // namespace

OpenApiDocument::OpenApiDocument(const std::string& yaml_text) {
  try {
    doc_ = to_json(YAML::Load(yaml_text));
  } catch (const YAML::Exception& e) {
    fail(std::string("bad YAML: ") + e.what());
  }
  const json& version = field(doc_, "openapi");
  if (!version.is_string() || version.get<std::string>().rfind("3.0.", 0) != 0)
    fail("not an OpenAPI 3.0 document: 'openapi' must be a string such as \"3.0.3\"");
  if (!doc_.contains("paths") || !doc_["paths"].is_object()) fail("the document has no paths");
  // Every schema a check can reach, linted now.
  std::set<std::string> seen;
  const auto lint_content = [&](const json& holder, const std::string& where) {
    for (const auto& [type, media] : field(holder, "content").items())
      if (media.contains("schema"))
        lint(doc_, media["schema"], where + "/content/" + escape(type) + "/schema", seen);
  };
  try {
    for (const auto& [name, schema] : field(field(doc_, "components"), "schemas").items())
      lint(doc_, schema, "#/components/schemas/" + escape(name), seen);
    for (const auto& [path, item] : doc_["paths"].items()) {
      if (path.empty() || path[0] != '/') fail("the path '" + path + "' does not start with /");
      if (item.contains("$ref")) fail(path + ": path item $refs are not supported");
      for (const auto& [method, operation] : item.items()) {
        if (!kMethods.count(method)) continue;  // parameters, summary, ...
        const std::string where = "#/paths/" + escape(path) + "/" + method;
        const auto params = parameters(doc_, item, operation);
        for (const auto& [key, param] : params)
          if (param->contains("schema"))
            lint(doc_, param->at("schema"), where + " parameter " + key.second, seen);
        for (const std::string& segment : segments(path)) {
          if (segment.find_first_of("{}") != std::string::npos && !is_template(segment))
            fail(where + ": only whole path segments can be templates");
          if (is_template(segment) &&
              !params.count({"path", segment.substr(1, segment.size() - 2)}))
            fail(where + ": the path parameter " + segment + " is not declared");
        }
        lint_content(deref(doc_, field(operation, "requestBody")), where + "/requestBody");
        if (field(operation, "responses").empty()) fail(where + ": no responses");
        for (const auto& [code, response] : operation["responses"].items()) {
          static const std::regex code_re("[1-5]([0-9][0-9]|XX)|default");
          if (!std::regex_match(code, code_re)) fail(where + ": '" + code + "' is not a status");
          lint_content(deref(doc_, response), where + "/responses/" + code);
        }
      }
    }
  } catch (const json::exception& e) {
    fail(std::string("a malformed document: ") + e.what());
  }
}

std::vector<std::string> OpenApiDocument::check_response(const std::string& method,
                                                         const std::string& path, int status,
                                                         const std::string& content_type,
                                                         const std::string& body) const {
  const std::string bare = path.substr(0, path.find('?'));
  if (bare.empty() || bare[0] != '/') return {"'" + path + "' is not a request path"};
  const std::vector<std::string> concrete = segments(bare);
  // Of the templates that match, the one with the most literal segments: OpenAPI matches
  // concrete paths before templated ones.
  std::string matched;
  std::map<std::string, std::string> args;
  int best = -1;
  for (const auto& [tmpl, item] : doc_["paths"].items()) {
    const std::vector<std::string> parts = segments(tmpl);
    std::map<std::string, std::string> values;
    int literal = 0;
    bool ok = parts.size() == concrete.size();
    for (size_t i = 0; ok && i < parts.size(); ++i) {
      const bool param = is_template(parts[i]);
      if (param) values[parts[i].substr(1, parts[i].size() - 2)] = concrete[i];
      ok = param ? !concrete[i].empty() : parts[i] == concrete[i];
      literal += !param;
    }
    if (ok && literal > best) std::tie(matched, args, best) = std::tie(tmpl, values, literal);
  }
  if (best < 0) return {"the path " + bare + " is not documented"};
  const json& item = doc_["paths"][matched];
  const std::string verb = lower(method);
  if (!kMethods.count(verb) || !item.contains(verb))
    return {method + " is not documented for " + matched};
  const json& operation = item[verb];

  Problems out;
  SchemaCheck checker{doc_, out};
  for (const auto& [key, param] : parameters(doc_, item, operation)) {
    if (key.first != "path" || !args.count(key.second) || !param->contains("schema")) continue;
    // A path parameter is text, read as JSON if its schema wants a number or a boolean.
    const json& schema = param->at("schema");
    const std::string type = deref(doc_, schema).value("type", "string");
    json value = json::parse(args[key.second], nullptr, false);
    if (!(type == "boolean" ? value.is_boolean() : type != "string" && value.is_number()))
      value = args[key.second];
    checker.check(schema, value, "path parameter " + key.second);
  }

  const json& responses = operation["responses"];
  const std::string code = std::to_string(status), range = code.substr(0, 1) + "XX";
  const std::string chosen = responses.contains(code)        ? code
                             : responses.contains(range)     ? range
                             : responses.contains("default") ? "default"
                                                             : "";
  if (chosen.empty()) {
    std::string documented;
    for (const auto& [c, r] : responses.items()) documented += (documented.empty() ? "" : ", ") + c;
    out.push_back("the status " + code + " is not documented (only " + documented + ")");
    return out;
  }
  const json& content = field(deref(doc_, responses[chosen]), "content");
  if (content.empty()) {
    if (!body.empty())
      out.push_back("a body of " + std::to_string(body.size()) +
                    " bytes, but the documented response has no content");
    return out;
  }
  // Media types compare without parameters and case: "Application/JSON; charset=utf-8".
  std::string media = lower(content_type.substr(0, content_type.find(';')));
  media.erase(media.find_last_not_of(" \t") + 1);
  media.erase(0, media.find_first_not_of(" \t"));
  const json* documented = nullptr;
  for (const auto& [key, value] : content.items())
    if (lower(key) == media) documented = &value;
  if (!documented) {
    out.push_back("the content type '" + content_type + "' is not documented");
    return out;
  }
  if (!documented->contains("schema")) return out;
  const json& schema = documented->at("schema");
  static const std::regex json_re(R"(application/(.+\+)?json)");
  if (!std::regex_match(media, json_re)) {
    checker.check(schema, body, "");  // a text body is checked as one string
    return out;
  }
  try {
    checker.check(schema, json::parse(body), "");
  } catch (const json::parse_error& e) {
    out.push_back(std::string("the body is not JSON: ") + e.what());
  }
  return out;
}

std::vector<std::string> OpenApiDocument::check_value(const std::string& schema_ref,
                                                      const json& value) const {
  const json schema = {{"$ref", schema_ref}};
  std::set<std::string> seen;
  lint(doc_, schema, "check_value", seen);
  Problems out;
  SchemaCheck{doc_, out}.check(schema, value, "");
  return out;
}

}  // namespace slv::server
