// A C interface to libsumo's C++ API (the eclipse-sumo wheel's libsumocpp.so), for the
// bridge's `libsumo-cpp` backend (bridge/src/cpp.rs). It exists because reading the state
// through libsumo's Python bindings costs more per step than the rest of skylane's loop
// (docs/performance.md). The Python module and this library are the same SUMO build, so
// both backends fly bit-identical traffic.
//
// Built by scripts/setup-sumo-cpp.sh into the venv. Every function returns 0 on success and
// 1 when SUMO raised; sk_last_error then says why. Strings come back as one buffer of
// NUL-terminated strings, back to back, owned by this library until its next call.

#include <libsumo/libsumo.h>

#include <cstddef>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

std::string last_error;
std::string strings;
std::vector<double> numbers;
std::vector<int> integers;

void push(const std::string& value) {
    strings.append(value);
    strings.push_back('\0');
}

// The strings of a buffer the caller built the same way.
std::vector<std::string> split(const char* blob, std::size_t count) {
    std::vector<std::string> out;
    out.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        out.emplace_back(blob);
        blob += out.back().size() + 1;
    }
    return out;
}

template <typename F>
int guarded(F&& body) {
    try {
        body();
        return 0;
    } catch (const std::exception& err) {
        last_error = err.what();
    } catch (...) {
        last_error = "unknown C++ exception from libsumo";
    }
    return 1;
}

void hand_out(const char** blob, std::size_t* bytes) {
    *blob = strings.data();
    *bytes = strings.size();
}

}  // namespace

extern "C" {

const char* sk_last_error() { return last_error.c_str(); }

// Starts SUMO with `args` (SUMO's options, no program name), or reloads it when running.
int sk_start(const char* args, std::size_t count, int reload) {
    return guarded([&] {
        std::vector<std::string> options = split(args, count);
        if (reload) {
            libsumo::Simulation::load(options);
        } else {
            options.insert(options.begin(), "sumo");
            libsumo::Simulation::start(options);
        }
    });
}

int sk_close() { return guarded([] { libsumo::Simulation::close(); }); }

int sk_step() { return guarded([] { libsumo::Simulation::step(); }); }

int sk_time(double* out) {
    return guarded([&] { *out = libsumo::Simulation::getTime(); });
}

// This step's collisions: four strings each (collider, victim, type, lane), and positions.
int sk_collisions(const char** blob, std::size_t* bytes, const double** positions,
                  std::size_t* count) {
    return guarded([&] {
        strings.clear();
        numbers.clear();
        for (const auto& hit : libsumo::Simulation::getCollisions()) {
            push(hit.collider);
            push(hit.victim);
            push(hit.type);
            push(hit.lane);
            numbers.push_back(hit.pos);
        }
        hand_out(blob, bytes);
        *positions = numbers.data();
        *count = numbers.size();
    });
}

int sk_vehicle_ids(const char** blob, std::size_t* bytes, std::size_t* count) {
    return guarded([&] {
        strings.clear();
        const auto ids = libsumo::Vehicle::getIDList();
        for (const auto& id : ids) push(id);
        hand_out(blob, bytes);
        *count = ids.size();
    });
}

// The bridge's per-step read, with the getters in the Python backend's order: for each of
// `count` vehicles five numbers (x, y, speed, angle, leader gap), its lane index, and two
// strings (lane id, leader id: empty without a leader).
int sk_read_states(const char* ids, std::size_t count, double lookahead, const double** values,
                   const int** lane_indices, const char** blob, std::size_t* bytes) {
    return guarded([&] {
        strings.clear();
        numbers.clear();
        integers.clear();
        for (const auto& id : split(ids, count)) {
            const auto position = libsumo::Vehicle::getPosition(id, false);
            const auto leader = libsumo::Vehicle::getLeader(id, lookahead);
            numbers.insert(numbers.end(), {position.x, position.y, libsumo::Vehicle::getSpeed(id),
                                           libsumo::Vehicle::getAngle(id), leader.second});
            integers.push_back(libsumo::Vehicle::getLaneIndex(id));
            push(libsumo::Vehicle::getLaneID(id));
            push(leader.first);
        }
        *values = numbers.data();
        *lane_indices = integers.data();
        hand_out(blob, bytes);
    });
}

int sk_vehicle_type(const char* id, const char** out) {
    return guarded([&] {
        strings = libsumo::Vehicle::getTypeID(id);
        *out = strings.c_str();
    });
}

// accel, decel, length, min gap of a vType.
int sk_type_limits(const char* type, double* out) {
    return guarded([&] {
        out[0] = libsumo::VehicleType::getAccel(type);
        out[1] = libsumo::VehicleType::getDecel(type);
        out[2] = libsumo::VehicleType::getLength(type);
        out[3] = libsumo::VehicleType::getMinGap(type);
    });
}

int sk_speed(const char* id, double* out) {
    return guarded([&] { *out = libsumo::Vehicle::getSpeed(id); });
}

int sk_lane_count(const char* lane, int* out) {
    return guarded([&] {
        *out = libsumo::Edge::getLaneNumber(libsumo::Lane::getEdgeID(lane));
    });
}

int sk_set_speed(const char* id, double speed) {
    return guarded([&] { libsumo::Vehicle::setSpeed(id, speed); });
}

int sk_set_max_speed(const char* id, double speed) {
    return guarded([&] { libsumo::Vehicle::setMaxSpeed(id, speed); });
}

int sk_set_speed_mode(const char* id, int mode) {
    return guarded([&] { libsumo::Vehicle::setSpeedMode(id, mode); });
}

int sk_set_lane_change_mode(const char* id, int mode) {
    return guarded([&] { libsumo::Vehicle::setLaneChangeMode(id, mode); });
}

int sk_change_lane(const char* id, int lane, double duration) {
    return guarded([&] { libsumo::Vehicle::changeLane(id, lane, duration); });
}

int sk_remove(const char* id) {
    return guarded([&] { libsumo::Vehicle::remove(id); });
}

int sk_version(const char** out) {
    return guarded([&] {
        strings = libsumo::Simulation::getVersion().second;
        *out = strings.c_str();
    });
}

// x0, y0, x1, y1.
int sk_net_boundary(double* out) {
    return guarded([&] {
        const auto corners = libsumo::Simulation::getNetBoundary().value;
        if (corners.size() != 2) throw std::runtime_error("the network boundary is not two corners");
        out[0] = corners[0].x;
        out[1] = corners[0].y;
        out[2] = corners[1].x;
        out[3] = corners[1].y;
    });
}

}  // extern "C"
