#!/usr/bin/env python3
"""Reads a Cyclone DDS trace (`<Tracing><Category>trace</Category>`) of the
Cyclone stage's subscriber and says, for every writer that the subscriber's
trajectory reader matched (one per `cnmp robot play`), what reached the
reader first after the match: a heartbeat (and which range it announced) or
the trajectory's DATA/DATAFRAG.

A volatile Cyclone reader that has seen no heartbeat of a writer takes the
first one it sees as the start of the stream (everything up to the
heartbeat's last sequence number counts as history and is skipped, then
acknowledged). So a play whose DATA came first was exposed: it arrived only
because its DATA was ahead of the heartbeat that announced it.

    cyclone_first_heartbeat.py TRACE [--topic rt/NAME]
"""

import argparse
import collections
import re

G = r"[0-9a-f]+:[0-9a-f]+:[0-9a-f]+:[0-9a-f]+"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trace")
    ap.add_argument("--topic", default="rt/scaled_joint_trajectory_controller/joint_trajectory")
    a = ap.parse_args()
    reader_re = re.compile(r"READER (" + G + r") QOS=\{.*topic_name=\"" + re.escape(a.topic) + "\"")
    conn_re = re.compile(r"ddsi_proxy_writer_add_connection\(pwr (" + G + r") rd (" + G + r")\)")
    hb_re = re.compile(r"HEARTBEAT\(F?L?#\d+:(\d+)\.\.(\d+) .*?(" + G + r")\?? -> ")
    data_re = re.compile(r"DATA(?:FRAG)?\((" + G + r") -> ")
    readers, matched, first = set(), [], {}
    with open(a.trace, errors="replace") as f:
        for line in f:
            m = reader_re.search(line)
            if m:
                readers.add(m.group(1))
                continue
            m = conn_re.search(line)
            if m and m.group(2) in readers:
                matched.append(m.group(1))
                first[m.group(1)] = None
                continue
            m = hb_re.search(line)
            if m and first.get(m.group(3), "") is None:
                first[m.group(3)] = f"heartbeat {m.group(1)}..{m.group(2)}"
                continue
            m = data_re.search(line)
            if m and first.get(m.group(1), "") is None:
                first[m.group(1)] = "the DATA (no heartbeat seen)"
    kinds = collections.Counter(first[w] or "nothing" for w in matched)
    print(f"{len(matched)} writers matched by the reader(s) on {a.topic}; first after the match:")
    for k, n in kinds.most_common():
        print(f"{n:5d}  {k}")


if __name__ == "__main__":
    main()
