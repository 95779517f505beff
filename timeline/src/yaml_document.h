#pragma once
// A read-only YAML document tree with source positions, built from libyaml's event parser.
// yaml-cpp 0.7 needs about 225 ms to load 10,000 keyframes on this machine; libyaml (the C
// parser under PyYAML) needs about 15 ms, which keeps loading a 10^4-key show under the 100 ms
// budget of issue [timeline]. The interface mirrors the small part of YAML::Node the show parser
// uses. Private to timeline/.
#include <deque>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dustdome::timeline::yaml {

// 0-based, as yaml-cpp's Mark; -1 when unknown.
struct Position {
    int pos = -1;
    int line = -1;
    int column = -1;
    bool is_null() const { return line < 0; }
};

struct ParseError {
    Position mark;
    std::string msg;
};

struct NodeData;

class Node {
public:
    Node() = default;
    explicit Node(const NodeData* d) : m_d(d) {}

    bool IsDefined() const;
    explicit operator bool() const { return IsDefined(); }
    bool IsNull() const;
    bool IsScalar() const;
    bool IsSequence() const;
    bool IsMap() const;
    const std::string& Scalar() const;  // "" unless a scalar
    Position Mark() const;
    std::size_t size() const;  // items of a sequence, pairs of a map

    Node operator[](std::size_t i) const;         // sequence item, or undefined
    Node operator[](std::string_view key) const;  // first value with this scalar key, or undefined
    Node operator[](const char* key) const { return (*this)[std::string_view(key)]; }
    Node operator[](int i) const { return (*this)[static_cast<std::size_t>(i)]; }

    // Map pairs (empty for other nodes).
    const std::pair<Node, Node>* begin() const;
    const std::pair<Node, Node>* end() const;

private:
    const NodeData* m_d = nullptr;
};

enum class Kind { Null, Scalar, Sequence, Map };

struct NodeData {
    Kind kind = Kind::Null;
    std::string scalar;
    Position mark;
    std::vector<Node> items;                   // Sequence
    std::vector<std::pair<Node, Node>> pairs;  // Map
    std::size_t expanded = 1;                  // nodes in this tree, aliases expanded
};

// Limits that keep a hostile document cheap (issue 18): libyaml's time grows with the square of
// the nesting depth (10^5 nested brackets took 25-50 s), and aliases let a small file stand for a
// huge tree ("billion laughs"), which the show parser would walk node by node. A show file
// nests about 6 deep and has no aliases that expand it much.
inline constexpr std::size_t k_maxDepth = 256;
// Nodes as the show parser sees them, every alias counted as the whole tree it names. This also
// bounds libyaml's work, which is most of the time to load a show: 2 million nodes (a show of
// 180,000 keyframes, 18 times the largest the timeline was built for) load in about 0.6 s on
// the 2-core test machine, whatever their syntax (docs/limits.md, "Measured").
inline constexpr std::size_t k_maxExpandedNodes = 2'000'000;

// Owns the nodes; Nodes stay valid while the Document lives.
class Document {
public:
    // Parses the first document of `text`; throws ParseError, also when the document nests
    // deeper than k_maxDepth or its aliases expand it beyond k_maxExpandedNodes.
    explicit Document(std::string_view text);
    Node root() const { return m_root; }

private:
    std::deque<NodeData> m_nodes;
    Node m_root;
};

}  // namespace dustdome::timeline::yaml
