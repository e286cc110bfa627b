/* bench_typed_cyclone: the plain Cyclone DDS program bench_typed compares icom's DDS transport
 * with. Only Cyclone's C API and the idlc C types of the same IDL (bench/idl/bench_msgs/msg/
 * Odometry.idl, the shipped sensor_msgs/msg/PointCloud2.idl); the same Cyclone configuration
 * string icom uses (icom::cyclone_config, passed in BENCH_TYPED_CYCLONE_CONFIG) and the QoS icom
 * gives a block-policy topic (reliable, keep-all, writer limited to 8 unacknowledged samples).
 * The same latency exchange as bench_typed: the writer stamps CLOCK_MONOTONIC into
 * header.stamp and writes; the reader takes the sample, subtracts the stamp and answers with an
 * Ack; only then the next message goes.
 *   bench_typed_cyclone ping odom|cloud DOMAIN TOPIC SECONDS   prints "median_us p99_us count"
 *   bench_typed_cyclone echo odom|cloud DOMAIN TOPIC           until SIGTERM */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_msgs/msg/Odometry.h"
#include "dds/dds.h"
#include "sensor_msgs/msg/PointCloud2.h"

static volatile sig_atomic_t stop_requested = 0;
static void on_term(int signal_number) {
  (void)signal_number;
  stop_requested = 1;
}

static int64_t monotonic_ns(void) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return (int64_t)now.tv_sec * 1000000000 + now.tv_nsec;
}

static int compare(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return x < y ? -1 : x > y;
}

static dds_qos_t* make_qos(int writer) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(5));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  if (writer) dds_qset_resource_limits(qos, 8, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  return qos;
}

static void fail(const char* what, dds_return_t rc) {
  fprintf(stderr, "bench_typed_cyclone: %s: %s\n", what, dds_strretcode(rc));
  exit(1);
}

int main(int argc, char** argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: bench_typed_cyclone ping|echo odom|cloud DOMAIN TOPIC [SECONDS]\n");
    return 2;
  }
  signal(SIGTERM, on_term);
  const int ping = strcmp(argv[1], "ping") == 0;
  const int cloud = strcmp(argv[2], "cloud") == 0;
  const dds_domainid_t domain_id = (dds_domainid_t)atoi(argv[3]);
  const double seconds = argc > 5 ? atof(argv[5]) : 1.0;
  const char* config = getenv("BENCH_TYPED_CYCLONE_CONFIG");
  dds_entity_t domain = dds_create_domain(domain_id, config != NULL ? config : "");
  if (domain < 0) fail("dds_create_domain", domain);
  dds_entity_t participant = dds_create_participant(domain_id, NULL, NULL);
  if (participant < 0) fail("dds_create_participant", participant);
  char name[256];
  snprintf(name, sizeof name, "%s_msg", argv[4]);
  const dds_topic_descriptor_t* desc =
      cloud ? &sensor_msgs_msg_PointCloud2_desc : &bench_msgs_msg_Odometry_desc;
  dds_entity_t msg_topic = dds_create_topic(participant, desc, name, NULL, NULL);
  snprintf(name, sizeof name, "%s_ack", argv[4]);
  dds_entity_t ack_topic = dds_create_topic(participant, &bench_msgs_msg_Ack_desc, name, NULL, NULL);
  if (msg_topic < 0 || ack_topic < 0) fail("dds_create_topic", msg_topic < 0 ? msg_topic : ack_topic);
  dds_qos_t* wqos = make_qos(1);
  dds_qos_t* rqos = make_qos(0);
  dds_entity_t writer = dds_create_writer(participant, ping ? msg_topic : ack_topic, wqos, NULL);
  dds_entity_t reader = dds_create_reader(participant, ping ? ack_topic : msg_topic, rqos, NULL);
  dds_delete_qos(wqos);
  dds_delete_qos(rqos);
  if (writer < 0 || reader < 0) fail("dds_create_writer/reader", writer < 0 ? writer : reader);
  dds_entity_t waitset = dds_create_waitset(participant);
  dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
  dds_waitset_attach(waitset, condition, 0);

  if (!ping) {
    while (!stop_requested) {
      if (dds_waitset_wait(waitset, NULL, 0, DDS_MSECS(100)) <= 0) continue;
      void* samples[1] = {NULL};
      dds_sample_info_t info[1];
      while (dds_take(reader, samples, info, 1, 1) > 0) { /* loaned from the reader */
        if (info[0].valid_data) {
          const struct builtin_interfaces_msg_Time* stamp =
              cloud ? &((const sensor_msgs_msg_PointCloud2*)samples[0])->header.stamp
                    : &((const bench_msgs_msg_Odometry*)samples[0])->header.stamp;
          const int64_t sent = (int64_t)stamp->sec * 1000000000 + stamp->nanosec;
          bench_msgs_msg_Ack ack = {monotonic_ns() - sent, (uint64_t)sent};
          dds_write(writer, &ack);
        }
        dds_return_loan(reader, samples, 1);
        samples[0] = NULL;
      }
    }
    dds_delete(domain);
    return 0;
  }

  /* The message the application holds; each write serialises it (as icom's publish does). */
  static char frame_id[] = "map/robot_0/base_footprint/odometry_frame";
  static char child_frame_id[] = "robot_0/base_link/odometry_child_frame";
  bench_msgs_msg_Odometry odom;
  memset(&odom, 0, sizeof odom);
  odom.header.frame_id = frame_id;
  odom.child_frame_id = child_frame_id;
  odom.pose.orientation.w = 1.0;
  odom.twist.linear.x = 0.5;
  sensor_msgs_msg_PointCloud2 pc;
  memset(&pc, 0, sizeof pc);
  static char names[4][4] = {"x", "y", "z", "rgb"};
  struct sensor_msgs_msg_PointField fields[4];
  for (uint32_t i = 0; i < 4; ++i) {
    fields[i].name = names[i];
    fields[i].offset = 4 * i;
    fields[i].datatype = i < 3 ? 7 : 6;
    fields[i].count = 1;
  }
  const uint32_t points = 98304; /* 1.5 MiB of x/y/z/rgb points, as bench_typed */
  pc.header.frame_id = frame_id;
  pc.height = 1;
  pc.width = points;
  pc.fields._length = pc.fields._maximum = 4;
  pc.fields._buffer = fields;
  pc.point_step = 16;
  pc.row_step = 16 * points;
  pc.data._length = pc.data._maximum = 16 * points;
  pc.data._buffer = malloc(16 * (size_t)points);
  memset(pc.data._buffer, 7, 16 * (size_t)points);
  pc.is_dense = true;
  struct builtin_interfaces_msg_Time* stamp = cloud ? &pc.header.stamp : &odom.header.stamp;
  const void* message = cloud ? (const void*)&pc : (const void*)&odom;

  size_t capacity = 1 << 16, count = 0;
  double* latencies = malloc(capacity * sizeof *latencies);
  int64_t number = 0;
  int ready = 0;
  for (int i = 0; i < 1000 && !ready && !stop_requested; ++i) {
    number = monotonic_ns();
    stamp->sec = (int32_t)(number / 1000000000);
    stamp->nanosec = (uint32_t)(number % 1000000000);
    dds_write(writer, message);
    for (;;) {
      if (dds_waitset_wait(waitset, NULL, 0, DDS_MSECS(20)) <= 0) break;
      bench_msgs_msg_Ack ack;
      void* samples[1] = {&ack};
      dds_sample_info_t info[1];
      while (dds_take(reader, samples, info, 1, 1) > 0)
        ready = ready || (info[0].valid_data && ack.number == (uint64_t)number);
      if (ready) break;
    }
  }
  const int64_t until = monotonic_ns() + (int64_t)(seconds * 1e9);
  while (ready && !stop_requested && monotonic_ns() < until) {
    number = monotonic_ns();
    stamp->sec = (int32_t)(number / 1000000000);
    stamp->nanosec = (uint32_t)(number % 1000000000);
    if (dds_write(writer, message) < 0) continue;
    int got = 0;
    while (!got) {
      if (dds_waitset_wait(waitset, NULL, 0, DDS_SECS(2)) <= 0) break;
      bench_msgs_msg_Ack ack;
      void* samples[1] = {&ack};
      dds_sample_info_t info[1];
      while (!got && dds_take(reader, samples, info, 1, 1) > 0) {
        if (!info[0].valid_data || ack.number != (uint64_t)number) continue;
        if (count == capacity) latencies = realloc(latencies, (capacity *= 2) * sizeof *latencies);
        latencies[count++] = (double)ack.latency_ns / 1000.0;
        got = 1;
      }
    }
    if (!got) break;
  }
  double median = 0, p99 = 0;
  if (count > 0) {
    qsort(latencies, count, sizeof *latencies, compare);
    median = latencies[count / 2];
    p99 = latencies[count * 99 / 100 < count ? count * 99 / 100 : count - 1];
  }
  printf("%.3f %.3f %zu\n", median, p99, count);
  free(latencies);
  free(pc.data._buffer);
  dds_delete(domain);
  return 0;
}
