// A flapwing client on eProsima Fast DDS (Debian's libfastrtps-dev 2.9), the foreign DDS
// implementation of the DDS Security tests: RustDDS talking to RustDDS proves only
// self-consistency. No rosidl: each topic carries raw CDR under its ROS type name, encoded and
// decoded here by hand from msg/msg/*.msg.
//
//   flapwing-fastdds-client [--enclave DIR] [--domain N] [--commands N] [--k-psi X]
//                           [--listen S] [--timeout S] [--namespace /flapwing]
//
// With --enclave, the participant uses DDS Security's builtin plugins (PKI-DH, Permissions,
// AES-GCM-GMAC) with the SROS2 enclave's files; without, it is a plain participant. It reads
// ~/state until ten samples arrived (and for S seconds more with --listen, counting them: the
// benchmark reads the node's CPU meanwhile), sends N commands (R3 of Table 4.1, k_psi = X + i/1000) one
// at a time, each once its predecessor's ~/command_status came back, then waits until
// /diagnostics shows the last k_psi in force. One line per event on stdout (see `say`);
// exit status 0 only if every step happened within --timeout seconds.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using Clock = std::chrono::steady_clock;

// ---- CDR (XCDR1, little endian), aligned from the start of the body after the 4-byte header.

struct CdrOut {
    std::vector<uint8_t> b{0x00, 0x01, 0x00, 0x00};  // CDR_LE
    void align(size_t n) { while ((b.size() - 4) % n) b.push_back(0); }
    template <class T> void put(T v) {
        align(sizeof(T));
        uint8_t raw[sizeof(T)];
        std::memcpy(raw, &v, sizeof(T));
        b.insert(b.end(), raw, raw + sizeof(T));
    }
    void str(const std::string& s) {
        put<uint32_t>(uint32_t(s.size() + 1));
        b.insert(b.end(), s.begin(), s.end());
        b.push_back(0);
    }
};

struct CdrIn {
    const std::vector<uint8_t>& b;
    size_t at = 4;
    bool ok;
    explicit CdrIn(const std::vector<uint8_t>& bytes)
        : b(bytes), ok(bytes.size() >= 4 && bytes[0] == 0 && bytes[1] == 1) {}
    template <class T> T get() {
        T v{};
        while ((at - 4) % sizeof(T)) at++;
        if (!ok || at + sizeof(T) > b.size()) { ok = false; return v; }
        std::memcpy(&v, &b[at], sizeof(T));
        at += sizeof(T);
        return v;
    }
    std::string str() {
        uint32_t n = get<uint32_t>();
        if (!ok || n == 0 || at + n > b.size()) { ok = false; return {}; }
        std::string s(reinterpret_cast<const char*>(&b[at]), n - 1);
        at += n;
        return s;
    }
};

// std_msgs/Header: builtin_interfaces/Time stamp, string frame_id.
static void skip_header(CdrIn& in) { in.get<int32_t>(); in.get<uint32_t>(); in.str(); }

// ---- One type for every topic: the sample is its serialized payload.

struct Raw { std::vector<uint8_t> bytes; };

class RawType : public TopicDataType {
public:
    RawType(const std::string& ros_type, uint32_t max_size) {
        setName(ros_type.c_str());
        m_typeSize = max_size + 4;
        m_isGetKeyDefined = false;
    }
    bool serialize(void* data, SerializedPayload_t* p) override {
        auto& v = static_cast<Raw*>(data)->bytes;
        if (v.size() > p->max_size) return false;
        std::memcpy(p->data, v.data(), v.size());
        p->length = uint32_t(v.size());
        p->encapsulation = CDR_LE;
        return true;
    }
    bool deserialize(SerializedPayload_t* p, void* data) override {
        static_cast<Raw*>(data)->bytes.assign(p->data, p->data + p->length);
        return true;
    }
    std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
        return [data] { return uint32_t(static_cast<Raw*>(data)->bytes.size()); };
    }
    void* createData() override { return new Raw(); }
    void deleteData(void* data) override { delete static_cast<Raw*>(data); }
    bool getKey(void*, InstanceHandle_t*, bool) override { return false; }
};

// ---- Output: one line per event, "word key=value ...", read by tests/security.rs and benches.

static Clock::time_point t_start;
static double since_start() { return std::chrono::duration<double>(Clock::now() - t_start).count(); }

template <class... A> static void say(const char* fmt, A... a) {
    std::printf(fmt, a...);
    std::printf("\n");
    std::fflush(stdout);
}

struct Args {
    std::string enclave, ns = "/flapwing";
    int domain = 0, commands = 1;
    double k_psi = 8.0, timeout = 90.0, listen = 0.0;
};

static bool parse(int argc, char** argv, Args& a) {
    for (int i = 1; i < argc; i++) {
        std::string k = argv[i];
        if (i + 1 >= argc) return false;
        std::string v = argv[++i];
        try {
            if (k == "--enclave") a.enclave = v;
            else if (k == "--namespace") a.ns = v;
            else if (k == "--domain") a.domain = std::stoi(v);
            else if (k == "--commands") a.commands = std::stoi(v);
            else if (k == "--k-psi") a.k_psi = std::stod(v);
            else if (k == "--timeout") a.timeout = std::stod(v);
            else if (k == "--listen") a.listen = std::stod(v);
            else return false;
        } catch (const std::exception&) {
            return false;
        }
    }
    return a.commands >= 1 && a.listen >= 0 && !a.ns.empty() && a.ns[0] == '/';
}

// The builtin plugins' properties with the enclave's files (the names sros2 writes).
static void secure(DomainParticipantQos& q, const std::string& dir) {
    auto f = [&](const char* name) { return "file://" + dir + "/" + name; };
    auto& p = q.properties().properties();
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", f("identity_ca.cert.pem"));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", f("cert.pem"));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", f("key.pem"));
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                   f("permissions_ca.cert.pem"));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", f("governance.p7s"));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", f("permissions.p7s"));
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

struct Status {
    bool accepted;
    std::string source, field, reason;
    uint64_t step;
    double k[4];
};

static bool decode_status(const Raw& r, Status& s) {
    CdrIn in(r.bytes);
    skip_header(in);
    s.accepted = in.get<uint8_t>() != 0;
    s.source = in.str();
    s.field = in.str();
    s.reason = in.str();
    s.step = in.get<uint64_t>();
    for (double& k : s.k) k = in.get<double>();
    return in.ok;
}

// The k_psi of the "<node>: solver" line of a diagnostic_msgs/DiagnosticArray, or NAN.
static double diagnosed_k_psi(const Raw& r) {
    CdrIn in(r.bytes);
    skip_header(in);
    uint32_t n = in.get<uint32_t>();
    for (uint32_t i = 0; in.ok && i < n; i++) {
        in.get<uint8_t>();
        std::string name = in.str();
        in.str();  // message
        in.str();  // hardware_id
        uint32_t kv = in.get<uint32_t>();
        bool solver = name.size() >= 6 && name.compare(name.size() - 6, 6, "solver") == 0;
        for (uint32_t j = 0; in.ok && j < kv; j++) {
            std::string key = in.str(), value = in.str();
            if (solver && key == "k_psi" && in.ok) {
                try { return std::stod(value); } catch (const std::exception&) { return NAN; }
            }
        }
    }
    return NAN;
}

static int fail(const char* what) {
    std::fprintf(stderr, "flapwing-fastdds-client: %s\n", what);
    return 1;
}

// Everything after the participant's creation; `main` deletes the participant whatever this
// returns (Fast DDS crashes at exit with a participant alive).
static int run(const Args& a, DomainParticipant* dp);

int main(int argc, char** argv) {
    Args a;
    if (!parse(argc, argv, a)) {
        std::fprintf(stderr, "usage: %s [--enclave DIR] [--domain N] [--commands N] [--k-psi X] "
                             "[--listen S] [--timeout S] [--namespace /flapwing]\n", argv[0]);
        return 2;
    }
    DomainParticipantQos pq;
    pq.name("flapwing_fastdds_client");
    // UDP only: the node's RustDDS has no shared-memory transport.
    pq.transport().use_builtin_transports = false;
    pq.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    if (!a.enclave.empty()) secure(pq, a.enclave);
    t_start = Clock::now();
    DomainParticipant* dp = DomainParticipantFactory::get_instance()->create_participant(
        DomainId_t(a.domain), pq);
    if (!dp) return fail("the participant was refused (see Fast DDS's log above)");
    say("participant secure=%d seconds=%.4f", a.enclave.empty() ? 0 : 1, since_start());
    int rc = run(a, dp);
    dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(dp);
    return rc;
}

static int run(const Args& a, DomainParticipant* dp) {
    const std::string p = a.ns.substr(1);
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(a.timeout));

    auto topic = [&](const std::string& name, const char* type, uint32_t max) {
        TypeSupport ts(new RawType(type, max));
        ts.register_type(dp);
        return dp->create_topic(name, type, TOPIC_QOS_DEFAULT);
    };
    Topic* state_t = topic("rt/" + p + "/state", "flapwing_msgs::msg::dds_::WingState_", 256);
    Topic* status_t = topic("rt/" + p + "/command_status",
                            "flapwing_msgs::msg::dds_::CommandStatus_", 8192);
    Topic* command_t = topic("rt/" + p + "/command", "flapwing_msgs::msg::dds_::WingCommand_", 256);
    Topic* diag_t = topic("rt/diagnostics", "diagnostic_msgs::msg::dds_::DiagnosticArray_", 65536);
    if (!state_t || !status_t || !command_t || !diag_t) return fail("could not create the topics");

    Subscriber* sub = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    Publisher* pub = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    // QoS as the node offers them (src/msgs/streams.rs): state best effort, statuses reliable
    // and transient local, commands reliable.
    DataReaderQos sq = DATAREADER_QOS_DEFAULT;
    sq.reliability().kind = BEST_EFFORT_RELIABILITY_QOS;
    sq.history().kind = KEEP_LAST_HISTORY_QOS;
    sq.history().depth = 10;
    DataReaderQos stq = DATAREADER_QOS_DEFAULT;
    stq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    stq.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
    stq.history().kind = KEEP_LAST_HISTORY_QOS;
    stq.history().depth = 100;
    DataReaderQos dq = DATAREADER_QOS_DEFAULT;
    dq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    dq.history().kind = KEEP_LAST_HISTORY_QOS;
    dq.history().depth = 10;
    DataWriterQos cq = DATAWRITER_QOS_DEFAULT;
    cq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    cq.durability().kind = VOLATILE_DURABILITY_QOS;
    cq.history().kind = KEEP_LAST_HISTORY_QOS;
    cq.history().depth = 1000;
    DataReader* state_r = sub ? sub->create_datareader(state_t, sq) : nullptr;
    DataReader* status_r = sub ? sub->create_datareader(status_t, stq) : nullptr;
    DataReader* diag_r = sub ? sub->create_datareader(diag_t, dq) : nullptr;
    DataWriter* cmd_w = pub ? pub->create_datawriter(command_t, cq) : nullptr;
    if (!state_r || !status_r || !diag_r || !cmd_w)
        return fail("an endpoint was refused (permissions?)");

    // 1. The first state samples: discovery (and, secure, authentication and key exchange).
    Raw raw;
    SampleInfo info;
    int decoded = 0;
    while (decoded < 10) {
        if (Clock::now() > deadline) return fail("no state sample");
        if (!state_r->wait_for_unread_message({0, 100000000})) continue;
        while (state_r->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) continue;
            CdrIn in(raw.bytes);
            skip_header(in);
            double v[10];  // stroke .. rotation_rate, angular_velocity, stroke_cycle
            for (double& x : v) x = in.get<double>();
            uint64_t wingbeat = in.get<uint64_t>(), step = in.get<uint64_t>();
            if (!in.ok || in.at != raw.bytes.size()) return fail("a state sample of the wrong size");
            if (decoded == 0) say("first_state seconds=%.4f", since_start());
            say("state stroke=%.9g deviation=%.9g rotation=%.9g stroke_rate=%.9g "
                "stroke_cycle=%.9g wingbeat=%llu step=%llu",
                v[0], v[1], v[2], v[3], v[9], (unsigned long long)wingbeat,
                (unsigned long long)step);
            decoded++;
        }
    }

    if (a.listen > 0) {
        say("listen_start seconds=%.4f", since_start());
        const auto t0 = Clock::now();
        const auto until = t0 + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(a.listen));
        long samples = 0;
        while (Clock::now() < until) {
            if (!state_r->wait_for_unread_message({0, 10000000})) continue;
            while (state_r->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK)
                samples += info.valid_data ? 1 : 0;
        }
        say("listen_end samples=%ld seconds=%.4f", samples,
            std::chrono::duration<double>(Clock::now() - t0).count());
    }

    // 2. Commands, one at a time. The first is resent every 0.5 s: ~/command is volatile and
    // the node's reader may match our writer after the state has arrived.
    double last_k_psi = NAN;
    for (int i = 0; i < a.commands; i++) {
        const double k[4] = {33.92, 1410.0, a.k_psi + i * 1e-3, 21.0};
        CdrOut c;
        auto now = std::chrono::system_clock::now().time_since_epoch();
        auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
        c.put<int32_t>(int32_t(ns / 1000000000));
        c.put<uint32_t>(uint32_t(ns % 1000000000));
        c.str("");
        for (double x : k) c.put<double>(x);
        Raw cmd{c.b};
        Clock::time_point sent{};
        bool answered = false;
        while (!answered) {
            if (Clock::now() > deadline) return fail("no command_status for a command");
            if (sent == Clock::time_point{} ||
                (i == 0 && Clock::now() - sent > std::chrono::milliseconds(500))) {
                if (!cmd_w->write(&cmd) && sent == Clock::time_point{})
                    return fail("the command write failed");
                sent = Clock::now();
            }
            if (!status_r->wait_for_unread_message({0, 50000000})) continue;
            while (status_r->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
                Status s;
                if (!info.valid_data) continue;
                if (!decode_status(raw, s)) return fail("a command_status of the wrong shape");
                if (s.source != "command" || s.k[2] != k[2]) continue;  // not this command's
                double ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
                say("status index=%d accepted=%d field=%s k_phi=%.17g k_theta=%.17g k_psi=%.17g "
                    "m_max=%.17g step=%llu latency_ms=%.4f",
                    i, s.accepted ? 1 : 0, s.field.c_str(), s.k[0], s.k[1], s.k[2], s.k[3],
                    (unsigned long long)s.step, ms);
                if (!s.accepted) return fail(("command refused: " + s.reason).c_str());
                answered = true;
                last_k_psi = k[2];
            }
        }
    }

    // 3. /diagnostics (1 Hz) reports the last command's k_psi in force.
    for (;;) {
        if (Clock::now() > deadline) return fail("/diagnostics never showed the command's k_psi");
        if (!diag_r->wait_for_unread_message({0, 200000000})) continue;
        while (diag_r->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) continue;
            double d = diagnosed_k_psi(raw);
            if (d == last_k_psi) {
                say("diagnostics k_psi=%.17g", d);
                return 0;
            }
        }
    }
}
