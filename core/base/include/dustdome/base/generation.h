#pragma once
// Content generations: a cache keyed by an object's address mistakes a new object at a reused
// address for the old one (issue 17 item 3: the scene preparer frees a grid before it allocates
// its successor, and the GPU showed the old texture). An object that holds a Generation gets a
// number no other object of the process has had, at construction and at every copy or
// assignment, so that a cache keyed by it re-uploads whatever may have changed. Code that
// changes an object's content in place calls bump().
#include <cstdint>

namespace dustdome {

class Generation {
public:
    Generation() : m_value(next()) {}
    Generation(const Generation&) : m_value(next()) {}
    Generation(Generation&&) noexcept : m_value(next()) {}
    Generation& operator=(const Generation&) {
        m_value = next();
        return *this;
    }
    Generation& operator=(Generation&&) noexcept {
        m_value = next();
        return *this;
    }

    void bump() { m_value = next(); }
    // Never 0 (a cache can use 0 for "nothing yet"), unique within the process.
    std::uint64_t value() const { return m_value; }

private:
    static std::uint64_t next();
    std::uint64_t m_value;
};

}  // namespace dustdome
