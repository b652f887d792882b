// The OpenAPI response validator on small handwritten documents, keyword by keyword and route by
// route, and on api/openapi.yaml itself: the API tests trust its verdicts, so each check is shown
// both to pass a good response and to refuse a bad one with a message that says where.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "server/openapi_validator.h"

#ifndef SLV_OPENAPI_YAML
#error "the build defines SLV_OPENAPI_YAML as the path of api/openapi.yaml"
#endif

namespace slv::server {
namespace {

using json = nlohmann::json;
using testing::ElementsAre;
using testing::HasSubstr;
using testing::IsEmpty;

// A document with no paths and these components/schemas (YAML, indented by four).
OpenApiDocument with_schemas(const std::string& schemas) {
  return OpenApiDocument("openapi: 3.0.3\npaths: {}\ncomponents:\n  schemas:\n" + schemas);
}

// The problems of `value` against `schema`, a schema in YAML flow style.
std::vector<std::string> problems(const std::string& schema, const json& value) {
  return with_schemas("    Thing: " + schema + "\n")
      .check_value("#/components/schemas/Thing", value);
}

// What loading `yaml` throws; empty if it loads.
std::string load_error(const std::string& yaml) {
  try {
    OpenApiDocument document(yaml);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string schema_error(const std::string& schema) {
  return load_error("openapi: 3.0.3\npaths: {}\ncomponents:\n  schemas:\n    Thing: " + schema);
}

TEST(OpenApiYaml, PlainScalarsAreTypedAndQuotedOrBlockOnesStayStrings) {
  const OpenApiDocument d(R"(openapi: 3.0.3
paths: {}
x:
  t: true
  f: False
  i: -12
  hex: 0x1f
  real: 1.5
  exp: 2e3
  tilde: ~
  nothing: null
  empty:
  version: 3.0.3
  yes: yes
  quoted_int: '12'
  quoted_bool: "true"
  quoted_null: '~'
  block: |
    12
  '200': ok
  list: [1, '1', a]
)");
  const json& x = d.document()["x"];
  EXPECT_EQ(x["t"], json(true));
  EXPECT_EQ(x["f"], json(false));
  EXPECT_TRUE(x["i"].is_number_integer() && x["i"] == -12);
  EXPECT_TRUE(x["hex"].is_number_integer() && x["hex"] == 31);
  EXPECT_TRUE(x["real"].is_number_float() && x["real"] == 1.5);
  EXPECT_TRUE(x["exp"].is_number_float() && x["exp"] == 2000.0);
  EXPECT_TRUE(x["tilde"].is_null() && x["nothing"].is_null() && x["empty"].is_null());
  EXPECT_EQ(x["version"], "3.0.3");
  EXPECT_EQ(x["yes"], "yes");  // a YAML 1.1 boolean, a string by 1.2
  EXPECT_EQ(x["quoted_int"], "12");
  EXPECT_EQ(x["quoted_bool"], "true");
  EXPECT_EQ(x["quoted_null"], "~");
  EXPECT_EQ(x["block"], "12\n");
  EXPECT_EQ(x["200"], "ok");
  EXPECT_EQ(x["list"], json::parse(R"([1, "1", "a"])"));
}

TEST(OpenApiDocument, RefusesWhatItCannotReadOrWouldNotCheck) {
  EXPECT_THAT(load_error("openapi: [3.0.3"), HasSubstr("bad YAML"));
  EXPECT_THAT(load_error("openapi: 3.1.0\npaths: {}"), HasSubstr("not an OpenAPI 3.0 document"));
  EXPECT_THAT(load_error("openapi: 3.0\npaths: {}"), HasSubstr("not an OpenAPI 3.0 document"));
  EXPECT_THAT(load_error("swagger: '2.0'\npaths: {}"), HasSubstr("not an OpenAPI 3.0 document"));
  EXPECT_THAT(load_error("openapi: 3.0.3"), HasSubstr("no paths"));
  EXPECT_THAT(load_error("openapi: 3.0.3\npaths: {}\npaths: {}"), HasSubstr("appears twice"));
  EXPECT_THAT(schema_error("{type: integer, multipleOf: 2}"),
              HasSubstr("#/components/schemas/Thing/multipleOf: the keyword is not supported"));
  EXPECT_THAT(schema_error("{properties: {a: {type: string, readOnly: true}}}"),
              HasSubstr("#/components/schemas/Thing/properties/a/readOnly"));
  EXPECT_THAT(schema_error("{type: text}"), HasSubstr("Thing/type: not a valid type"));
  EXPECT_THAT(schema_error("{minLength: -1}"), HasSubstr("not a valid minLength"));
  EXPECT_THAT(schema_error("{required: [1]}"), HasSubstr("not a valid required"));
  EXPECT_THAT(schema_error("{exclusiveMinimum: true}"), HasSubstr("without its minimum"));
  EXPECT_THAT(schema_error("{pattern: '(['}"), HasSubstr("Thing/pattern"));
  EXPECT_THAT(schema_error("{$ref: '#/components/schemas/Nothing'}"), HasSubstr("points nowhere"));
  EXPECT_THAT(schema_error("{$ref: 'other.yaml#/Thing'}"), HasSubstr("only local references"));
  EXPECT_THAT(schema_error("{$ref: '#/components/schemas/Thing', nullable: true}"),
              HasSubstr("ignores 'nullable' beside $ref"));
  const std::string item = "openapi: 3.0.3\npaths:\n  ";
  const std::string ok = ": {get: {responses: {'200': {description: x}}}}";
  EXPECT_THAT(load_error(item + "/a/{id}" + ok), HasSubstr("{id} is not declared"));
  EXPECT_THAT(load_error(item + "/a/{id}.json" + ok), HasSubstr("only whole path segments"));
  EXPECT_THAT(load_error(item + "/a: {get: {responses: {ok: {description: x}}}}"),
              HasSubstr("'ok' is not a status"));
  EXPECT_THAT(load_error(item + "/a: {get: {responses: {}}}"), HasSubstr("no responses"));
}

TEST(OpenApiSchema, TypesAndNullable) {
  EXPECT_THAT(problems("{type: string}", "x"), IsEmpty());
  EXPECT_THAT(problems("{type: string}", 5), ElementsAre("(root): expected string, got integer"));
  EXPECT_THAT(problems("{type: string}", nullptr),
              ElementsAre("(root): expected string, got null"));
  EXPECT_THAT(problems("{type: integer}", 3), IsEmpty());
  EXPECT_THAT(problems("{type: integer}", 3.0), IsEmpty());  // an integral JSON number
  EXPECT_THAT(problems("{type: integer}", 3.5),
              ElementsAre("(root): expected integer, got number"));
  EXPECT_THAT(problems("{type: number}", 3), IsEmpty());
  EXPECT_THAT(problems("{type: number}", "3"), ElementsAre("(root): expected number, got string"));
  EXPECT_THAT(problems("{type: boolean}", false), IsEmpty());
  EXPECT_THAT(problems("{type: boolean}", 1), ElementsAre("(root): expected boolean, got integer"));
  EXPECT_THAT(problems("{type: array}", json::array()), IsEmpty());
  EXPECT_THAT(problems("{type: array}", json::object()),
              ElementsAre("(root): expected array, got object"));
  EXPECT_THAT(problems("{type: object}", json::object()), IsEmpty());
  EXPECT_THAT(problems("{type: object}", json::array()),
              ElementsAre("(root): expected object, got array"));
  EXPECT_THAT(problems("{type: string, nullable: true}", nullptr), IsEmpty());
  EXPECT_THAT(problems("{type: string, nullable: true}", 1),
              ElementsAre("(root): expected string, got integer"));
  // Annotations are no checks.
  EXPECT_THAT(problems("{type: string, description: d, format: binary, example: e, title: t}", "x"),
              IsEmpty());
}

TEST(OpenApiSchema, EnumRequiredPropertiesAndAdditionalProperties) {
  EXPECT_THAT(problems("{enum: [a, 2]}", 2), IsEmpty());
  EXPECT_THAT(problems("{enum: [a, 2]}", "b"), ElementsAre(R"((root): "b" is not one of ["a",2])"));
  EXPECT_THAT(problems("{required: [a]}", {{"a", 1}}), IsEmpty());
  EXPECT_THAT(problems("{required: [a]}", json::object()),
              ElementsAre("(root): missing required property 'a'"));
  const std::string er = "{properties: {er: {properties: {loss: {items: {type: number}}}}}}";
  EXPECT_THAT(problems(er, json::parse(R"({"er": {"loss": [1, 2.5, 3]}})")), IsEmpty());
  EXPECT_THAT(problems(er, json::parse(R"({"er": {"loss": [1, 2, "x"]}})")),
              ElementsAre("/er/loss/2: expected number, got string"));
  EXPECT_THAT(problems("{properties: {a/b: {type: string}}}", {{"a/b", 1}}),
              ElementsAre("/a~1b: expected string, got integer"));
  const std::string closed = "{properties: {a: {}}, additionalProperties: false}";
  EXPECT_THAT(problems(closed, {{"a", 1}}), IsEmpty());
  EXPECT_THAT(problems(closed, {{"a", 1}, {"b", 2}}),
              ElementsAre("/b: not an allowed property (additionalProperties: false)"));
  EXPECT_THAT(problems("{properties: {a: {}}}", {{"b", 2}}), IsEmpty());  // true by default
  const std::string numbers = "{additionalProperties: {type: number}}";
  EXPECT_THAT(problems(numbers, {{"x", 1}}), IsEmpty());
  EXPECT_THAT(problems(numbers, {{"x", "1"}}), ElementsAre("/x: expected number, got string"));
}

TEST(OpenApiSchema, SizesPatternsAndBounds) {
  const std::string array = "{minItems: 2, maxItems: 3}";
  EXPECT_THAT(problems(array, {1, 2}), IsEmpty());
  EXPECT_THAT(problems(array, {1}), ElementsAre("(root): 1 items, minItems is 2"));
  EXPECT_THAT(problems(array, {1, 2, 3, 4}), ElementsAre("(root): 4 items, maxItems is 3"));
  // Lengths count code points: "é" is two bytes of UTF-8 but one character.
  const std::string text = "{minLength: 2, maxLength: 3}";
  EXPECT_THAT(problems(text, "\xc3\xa9\xc3\xa9\xc3\xa9"), IsEmpty());
  EXPECT_THAT(problems(text, "\xc3\xa9"), ElementsAre("(root): 1 characters, minLength is 2"));
  EXPECT_THAT(problems(text, "abcd"), ElementsAre("(root): 4 characters, maxLength is 3"));
  // A pattern is searched for, not matched whole, unless it is anchored.
  EXPECT_THAT(problems("{pattern: 'b+'}", "abbc"), IsEmpty());
  EXPECT_THAT(problems("{pattern: 'b+'}", "ac"),
              ElementsAre(R"((root): "ac" does not match the pattern b+)"));
  EXPECT_THAT(problems("{pattern: '^[0-9]+$'}", "12"), IsEmpty());
  EXPECT_THAT(problems("{pattern: '^[0-9]+$'}", "12a"), ElementsAre(HasSubstr("does not match")));
  const std::string closed = "{minimum: 0, maximum: 10}";
  EXPECT_THAT(problems(closed, 0), IsEmpty());
  EXPECT_THAT(problems(closed, 10.0), IsEmpty());
  EXPECT_THAT(problems(closed, -1), ElementsAre("(root): -1 is out of range: minimum 0"));
  EXPECT_THAT(problems(closed, 10.5), ElementsAre("(root): 10.5 is out of range: maximum 10"));
  const std::string open =
      "{minimum: 0, exclusiveMinimum: true, maximum: 1, exclusiveMaximum: true}";
  EXPECT_THAT(problems(open, 0.5), IsEmpty());
  EXPECT_THAT(problems(open, 0), ElementsAre("(root): 0 is out of range: exclusive minimum 0"));
  EXPECT_THAT(problems(open, 1), ElementsAre("(root): 1 is out of range: exclusive maximum 1"));
}

TEST(OpenApiSchema, RefsAndCombinations) {
  const OpenApiDocument d = with_schemas(R"(
    Base: {type: object, required: [a], properties: {a: {type: integer}}}
    Both:
      allOf:
        - {$ref: '#/components/schemas/Base'}
        - {type: object, required: [b]}
    Tree:
      type: object
      properties:
        name: {type: string}
        children: {type: array, items: {$ref: '#/components/schemas/Tree'}}
    One: {oneOf: [{type: integer}, {type: number}]}
    Any: {anyOf: [{type: string}, {type: integer}]}
)");
  EXPECT_THAT(d.check_value("#/components/schemas/Both", {{"a", 1}, {"b", 2}}), IsEmpty());
  EXPECT_THAT(
      d.check_value("#/components/schemas/Both", {{"a", "x"}}),
      ElementsAre("/a: expected integer, got string", "(root): missing required property 'b'"));
  const json tree = json::parse(R"({"children": [{"children": [{"name": 7}]}]})");
  EXPECT_THAT(d.check_value("#/components/schemas/Tree", tree),
              ElementsAre("/children/0/children/0/name: expected string, got integer"));
  EXPECT_THAT(d.check_value("#/components/schemas/Base/properties/a", 1), IsEmpty());
  EXPECT_THAT(d.check_value("#/components/schemas/One", 1.5), IsEmpty());
  EXPECT_THAT(d.check_value("#/components/schemas/One", 1),
              ElementsAre("(root): matches 2 of oneOf's schemas, not one"));
  EXPECT_THAT(
      d.check_value("#/components/schemas/One", "x"),
      ElementsAre("(root): matches none of oneOf: [0] (root): expected integer, got string; "
                  "[1] (root): expected number, got string"));
  EXPECT_THAT(d.check_value("#/components/schemas/Any", 1), IsEmpty());
  EXPECT_THAT(d.check_value("#/components/schemas/Any", true),
              ElementsAre(HasSubstr("(root): matches none of anyOf")));
  EXPECT_THROW(d.check_value("#/components/schemas/Nothing", 1), std::runtime_error);
}

const char* const kApi = R"(
openapi: 3.0.3
info: {title: test, version: '1'}
paths:
  /things:
    get:
      responses:
        '200':
          description: All things.
          content:
            application/json:
              schema: {type: array, items: {$ref: '#/components/schemas/Thing'}}
  /things/special:
    get:
      responses:
        '200': {description: No content.}
  /things/{id}:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string, pattern: '^[0-9a-f]{4}$'}}
    get:
      responses:
        '200':
          description: One thing.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Thing'}
            text/plain:
              schema: {type: string, maxLength: 5}
        '404': {$ref: '#/components/responses/Error'}
        5XX: {$ref: '#/components/responses/Error'}
    delete:
      parameters:
        - {name: id, in: path, required: true, schema: {type: string, pattern: '^[0-9a-f]{8}$'}}
      responses:
        '204': {description: Deleted.}
        default: {$ref: '#/components/responses/Error'}
  /pages/{n}:
    get:
      parameters: [{name: n, in: path, required: true, schema: {type: integer, minimum: 1}}]
      responses:
        '200': {description: A page.}
components:
  responses:
    Error:
      description: An error.
      content:
        application/json:
          schema: {$ref: '#/components/schemas/Error'}
  schemas:
    Thing: {type: object, required: [id], properties: {id: {type: string}}}
    Error: {type: object, required: [error], properties: {error: {type: string}}}
)";

TEST(OpenApiResponse, PathsMatchTemplatesAndTheirParameters) {
  const OpenApiDocument api(kApi);
  const std::string thing = R"({"id": "a"})";
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "application/json", thing), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/00ff?x=1", 200, "application/json", thing),
              IsEmpty());
  EXPECT_THAT(api.check_response("get", "/things", 200, "application/json", "[" + thing + "]"),
              IsEmpty());
  // A concrete path before a template it also matches.
  EXPECT_THAT(api.check_response("GET", "/things/special", 200, "", ""), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/xyz", 200, "application/json", thing),
              ElementsAre(R"(path parameter id: "xyz" does not match the pattern ^[0-9a-f]{4}$)"));
  // The operation's parameter overrides the path item's.
  EXPECT_THAT(api.check_response("DELETE", "/things/0000ffff", 204, "", ""), IsEmpty());
  EXPECT_THAT(api.check_response("DELETE", "/things/00ff", 204, "", ""),
              ElementsAre(HasSubstr("path parameter id: \"00ff\" does not match")));
  // A numeric parameter is read as a number.
  EXPECT_THAT(api.check_response("GET", "/pages/3", 200, "", ""), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/pages/0", 200, "", ""),
              ElementsAre("path parameter n: 0 is out of range: minimum 1"));
  EXPECT_THAT(api.check_response("GET", "/pages/x", 200, "", ""),
              ElementsAre("path parameter n: expected integer, got string"));
}

TEST(OpenApiResponse, UndocumentedPathsMethodsAndStatusesAreRefused) {
  const OpenApiDocument api(kApi);
  EXPECT_THAT(api.check_response("GET", "/nothing", 200, "", ""),
              ElementsAre("the path /nothing is not documented"));
  EXPECT_THAT(api.check_response("GET", "/things/00ff/more", 200, "", ""),
              ElementsAre("the path /things/00ff/more is not documented"));
  EXPECT_THAT(api.check_response("GET", "/things/", 200, "", ""),  // {id} needs a segment
              ElementsAre("the path /things/ is not documented"));
  EXPECT_THAT(api.check_response("GET", "things", 200, "", ""),
              ElementsAre("'things' is not a request path"));
  EXPECT_THAT(api.check_response("POST", "/things", 200, "", ""),
              ElementsAre("POST is not documented for /things"));
  EXPECT_THAT(api.check_response("GET", "/things", 500, "application/json", "{}"),
              ElementsAre("the status 500 is not documented (only 200)"));
  // Statuses by range and by default, and responses by $ref.
  const std::string error = R"({"error": "x"})";
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 503, "application/json", error), IsEmpty());
  EXPECT_THAT(api.check_response("DELETE", "/things/0000ffff", 418, "application/json", error),
              IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 404, "application/json", R"({"error": 1})"),
              ElementsAre("/error: expected string, got integer"));
}

TEST(OpenApiResponse, ContentTypesAndBodies) {
  const OpenApiDocument api(kApi);
  const std::string thing = R"({"id": "a"})";
  EXPECT_THAT(
      api.check_response("GET", "/things/00ff", 200, "application/json; charset=utf-8", thing),
      IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "Application/JSON", thing), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "text/html", thing),
              ElementsAre("the content type 'text/html' is not documented"));
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "application/json", R"({"id": 1})"),
              ElementsAre("/id: expected string, got integer"));
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "application/json", "{"),
              ElementsAre(HasSubstr("the body is not JSON")));
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "application/json", ""),
              ElementsAre(HasSubstr("the body is not JSON")));
  // A text body is checked as one string.
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "text/plain", "hello"), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/00ff", 200, "text/plain", "hello!"),
              ElementsAre("(root): 6 characters, maxLength is 5"));
  // A response documented without content must have none, whatever its content type.
  EXPECT_THAT(api.check_response("GET", "/things/special", 200, "text/plain", ""), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/things/special", 200, "text/plain", "x"),
              ElementsAre("a body of 1 bytes, but the documented response has no content"));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(OpenApiRealDocument, LoadsAndChecksErrorBodies) {
  const std::string yaml = read_file(SLV_OPENAPI_YAML);
  ASSERT_FALSE(yaml.empty()) << SLV_OPENAPI_YAML;
  const OpenApiDocument api(yaml);
  EXPECT_THAT(api.check_response("POST", "/v1/sessions", 400, "application/json",
                                 R"({"error":{"code":"x","message":"y"}})"),
              IsEmpty());
  EXPECT_THAT(api.check_response("POST", "/v1/sessions", 400, "application/json",
                                 R"({"error":{"code":1}})"),
              ElementsAre("/error: missing required property 'message'",
                          "/error/code: expected string, got integer"));
  const std::string id = "/v1/sessions/0123456789abcdef0123456789abcdef";
  const std::string missing = R"({"error":{"code":"session_not_found","message":"m"}})";
  EXPECT_THAT(api.check_response("GET", id, 404, "application/json", missing), IsEmpty());
  EXPECT_THAT(api.check_response("GET", "/v1/sessions/XYZ", 404, "application/json", missing),
              ElementsAre(HasSubstr("path parameter id")));
}

}  // namespace
}  // namespace slv::server
