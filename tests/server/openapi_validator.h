// An OpenAPI 3.0 response validator for the server's tests: api/openapi.yaml, read with yaml-cpp,
// checks that real responses are what the document says (path, method, status, media type, and
// the body against its schema), so the document cannot drift away from the server unnoticed.
//
// Schema keywords understood (an OpenAPI 3.0 subset): $ref (local "#/..." pointers), type,
// nullable, enum, required, properties, additionalProperties (default true), items, minItems,
// maxItems, minLength, maxLength (counted in Unicode code points of UTF-8 text), pattern
// (ECMAScript std::regex, searched as JSON Schema says: unanchored unless it has ^ or $), minimum,
// maximum, exclusiveMinimum, exclusiveMaximum (3.0 booleans), allOf, oneOf, anyOf; description,
// format, example and title are annotations. A schema with any other keyword is refused when the
// document is loaded: that keyword would silently go unchecked.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace slv::server {

class OpenApiDocument {
 public:
  // Throws std::runtime_error on bad YAML, a document that is not OpenAPI 3.0, a $ref that points
  // nowhere or a schema with a keyword not listed above. Plain YAML scalars follow the YAML
  // 1.2 core schema (true/false, null and ~, integers, floats; 1.1's yes/no stay strings); quoted
  // and block scalars stay strings, so '200' is the string "200".
  explicit OpenApiDocument(const std::string& yaml_text);

  // The problems of one response; empty if it matches. `path` is the concrete request path (a
  // query string is ignored), matched against the path templates, each {name} one non-empty
  // segment whose value must pass the path parameter's schema. The method must be documented for
  // it, and the status (exactly, as 4XX, or as "default"). A documented response with content
  // needs one of its media types (parameters such as "; charset=utf-8" dropped) and a body that
  // passes the schema: parsed if the type is JSON (application/json or +json), else as one string.
  // A documented response without content needs an empty body. Response headers are not checked.
  // Body problems start with the JSON pointer of the value: "/er/loss/2: expected number, ...".
  std::vector<std::string> check_response(const std::string& method, const std::string& path,
                                          int status, const std::string& content_type,
                                          const std::string& body) const;

  // The problems of a value against the schema a local $ref names, e.g.
  // "#/components/schemas/Session"; throws std::runtime_error if it names no valid schema.
  std::vector<std::string> check_value(const std::string& schema_ref,
                                       const nlohmann::json& value) const;

  // The whole document as JSON.
  const nlohmann::json& document() const { return doc_; }

 private:
  nlohmann::json doc_;
};

}  // namespace slv::server
