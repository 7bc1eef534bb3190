"""The listening TCP sockets of processes, read from /proc (Linux; standard library only, so a
YADE script can import it too)."""

import os

LISTEN = "0A"  # the TCP state LISTEN in /proc/net/tcp and tcp6


def listening_inodes():
    """Inodes (str) of every TCP socket of this network namespace in state LISTEN, IPv4 and
    IPv6."""
    inodes = set()
    for name in ("tcp", "tcp6"):
        try:
            with open("/proc/net/" + name) as f:
                rows = [line.split() for line in f.readlines()[1:]]
        except FileNotFoundError:  # no IPv6
            continue
        inodes.update(row[9] for row in rows if row[3] == LISTEN)
    return inodes


def socket_inodes(pid):
    """Inodes (str) of the sockets process ``pid`` holds open (its /proc/<pid>/fd links)."""
    folder = "/proc/%d/fd" % pid
    inodes = set()
    for fd in os.listdir(folder):
        try:
            target = os.readlink(os.path.join(folder, fd))
        except FileNotFoundError:  # closed meanwhile
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:["):-1])
    return inodes


def descendants(pid):
    """Process ids of every process below ``pid`` (children, their children, ...)."""
    children = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open("/proc/%s/stat" % entry) as f:
                    stat = f.read()
            except OSError:  # ended meanwhile
                continue
            parent = int(stat.rsplit(")", 1)[1].split()[1])  # the name may hold spaces
            children.setdefault(parent, []).append(int(entry))
    found, todo = [], [pid]
    while todo:
        kids = children.get(todo.pop(), [])
        found += kids
        todo += kids
    return found


def listening(pids):
    """{pid: number of its TCP sockets in state LISTEN} for the pids holding any."""
    inodes = listening_inodes()
    counts = {pid: len(socket_inodes(pid) & inodes) for pid in pids}
    return {pid: n for pid, n in counts.items() if n}
