#!/usr/bin/python3
"""Offline checks of deploy/: the Kubernetes manifests, the compose file and the Dockerfile.

No cluster or docker daemon is needed. Checks: every YAML document parses and has the
fields its kind needs; selectors match pod labels; every volume mount, ConfigMap, claim and
Secret item is declared; Services expose exactly the ports the service config binds and are
the hosts its clients dial; each pod holds the key files its role's security settings name;
the ConfigMap carries deploy/configs/service_cluster.pbtxt verbatim; the compose services
dial each other by name; the Dockerfile's runtime stage is non-root, has a healthcheck, and
installs the package of every shared library the built `spirl` binary needs.
Usage: check_manifests.py REPO_ROOT [SPIRL_BINARY]
"""
import os
import re
import subprocess
import sys

import yaml

failures = []


def check(condition, what):
    if not condition:
        failures.append(what)


def endpoints(pbtxt):
    """(field, host, port) of every tcp:// endpoint in a service config."""
    return [(m.group(1), m.group(2), int(m.group(3)))
            for m in re.finditer(r'(\w+):\s*"tcp://([^:"]+):(\d+)"', pbtxt)]


def security_paths(pbtxt):
    return dict(re.findall(r'(server_key|authorized_clients|client_key|server_public_key):\s*"([^"]+)"', pbtxt))


def pod_files(spec, volumes):
    """Files a pod sees under its mounts, from Secret items (path -> key)."""
    files = set()
    for container in spec["containers"]:
        for mount in container.get("volumeMounts", []):
            volume = volumes.get(mount["name"], {})
            for item in volume.get("secret", {}).get("items", []):
                files.add(os.path.join(mount["mountPath"], item["path"]))
    return files


def check_k8s(root):
    docs = []
    k8s = os.path.join(root, "deploy", "k8s")
    for name in sorted(os.listdir(k8s)):
        if name.endswith(".yaml"):
            with open(os.path.join(k8s, name)) as f:
                docs += [(name, d) for d in yaml.safe_load_all(f) if d]
    check(docs, "deploy/k8s holds no manifests")
    kinds = {}
    for name, d in docs:
        for field in ("apiVersion", "kind", "metadata"):
            check(field in d, f"{name}: a document has no {field}")
        kinds.setdefault(d["kind"], []).append(d)
        check(d["kind"] in {"ConfigMap", "Service", "StatefulSet", "Deployment", "PersistentVolumeClaim"},
              f"{name}: unexpected kind {d['kind']}")
    configmaps = {d["metadata"]["name"]: d for d in kinds.get("ConfigMap", [])}
    claims = {d["metadata"]["name"] for d in kinds.get("PersistentVolumeClaim", [])}
    with open(os.path.join(root, "deploy", "configs", "service_cluster.pbtxt")) as f:
        cluster_config = f.read()
    check(configmaps.get("spirl-config", {}).get("data", {}).get("service.pbtxt", "").strip() == cluster_config.strip(),
          "ConfigMap spirl-config's service.pbtxt differs from deploy/configs/service_cluster.pbtxt")
    workloads = kinds.get("StatefulSet", []) + kinds.get("Deployment", [])
    pods = {}
    for w in workloads:
        wname = w["metadata"]["name"]
        spec = w["spec"]["template"]["spec"]
        labels = w["spec"]["template"]["metadata"]["labels"]
        selector = w["spec"]["selector"]["matchLabels"]
        check(all(labels.get(k) == v for k, v in selector.items()), f"{wname}: selector does not match its pod labels")
        volumes = {v["name"]: v for v in spec.get("volumes", [])}
        templates = {t["metadata"]["name"] for t in w["spec"].get("volumeClaimTemplates", [])}
        check(spec.get("securityContext", {}).get("runAsNonRoot") is True, f"{wname}: pods must run as non-root")
        for c in spec["containers"]:
            check(c.get("image"), f"{wname}: container {c['name']} has no image")
            check("spirl" in " ".join(c.get("command", []) + c.get("args", [])) or c.get("args"),
                  f"{wname}: container {c['name']} runs no spirl command")
            for m in c.get("volumeMounts", []):
                check(m["name"] in volumes or m["name"] in templates, f"{wname}: mount {m['name']} has no volume")
        for v in volumes.values():
            if "configMap" in v:
                check(v["configMap"]["name"] in configmaps, f"{wname}: ConfigMap {v['configMap']['name']} is not defined")
            if "persistentVolumeClaim" in v:
                check(v["persistentVolumeClaim"]["claimName"] in claims,
                      f"{wname}: claim {v['persistentVolumeClaim']['claimName']} is not defined")
            if "secret" in v:
                check(v["secret"]["secretName"] == "spirl-keys", f"{wname}: unknown Secret {v['secret']['secretName']}")
        pods[labels.get("role")] = (labels, pod_files(spec, volumes), spec)
    # Services: selectors hit a workload; ports are the ones the config binds.
    services = {d["metadata"]["name"]: d for d in kinds.get("Service", [])}
    bound = {port for field, host, port in endpoints(cluster_config) if host == "0.0.0.0"}
    exposed = set()
    for sname, s in services.items():
        sel = s["spec"]["selector"]
        check(any(all(l.get(k) == v for k, v in sel.items()) for l, _, _ in pods.values()),
              f"Service {sname} selects no pod")
        exposed |= {p["port"] for p in s["spec"]["ports"]}
    check(bound == exposed, f"Services expose ports {sorted(exposed)}, the config binds {sorted(bound)}")
    for field, host, port in endpoints(cluster_config):
        if host != "0.0.0.0":
            check(host in services, f"config {field} dials {host}, which is not a Service")
            check(port in {p["port"] for p in services.get(host, {}).get("spec", {}).get("ports", [])},
                  f"config {field} dials {host}:{port}, which that Service does not expose")
    # Keys: servers hold the server key pair and the allow-list; clients their key and the server's public key.
    paths = security_paths(cluster_config)
    check(len(paths) == 4, "service_cluster.pbtxt must configure CURVE (all four security paths)")
    for role, (_, files, _) in pods.items():
        need = []
        if role in ("replay", "learner"):
            need += [paths.get("server_key"), paths.get("server_public_key")]
            check(any(f.startswith(paths.get("authorized_clients", "?") + "/") for f in files),
                  f"{role} pods have no authorized client keys")
        if role in ("learner", "actor", "evaluator"):
            need += [paths.get("client_key"), paths.get("server_public_key")]
        for n in need:
            check(n in files, f"{role} pods lack {n}")


def check_compose(root):
    with open(os.path.join(root, "deploy", "docker-compose.yml")) as f:
        compose = yaml.safe_load(f)
    services = compose.get("services", {})
    check({"replay", "learner", "evaluator", "actor"} <= set(services), "compose needs replay, learner, evaluator, actor")
    for name, s in services.items():
        build = s.get("build", {})
        if build:
            check(os.path.exists(os.path.join(root, "deploy", build["context"], build["dockerfile"])),
                  f"compose {name}: no Dockerfile at {build}")
        for v in s.get("volumes", []):
            source = v.split(":")[0]
            if source.startswith("./"):
                check(os.path.exists(os.path.join(root, "deploy", source)), f"compose {name}: {source} does not exist")
    with open(os.path.join(root, "deploy", "configs", "service_compose.pbtxt")) as f:
        config = f.read()
    for field, host, port in endpoints(config):
        check(host == "0.0.0.0" or host in services, f"service_compose.pbtxt {field} dials {host}, not a compose service")


def check_dockerfile(root, binary):
    with open(os.path.join(root, "deploy", "Dockerfile")) as f:
        text = f.read()
    check("ARG BASE=debian:bookworm" in text, "Dockerfile: base image must be a build argument defaulting to debian:bookworm")
    stages = {}
    for stage in text.split("\nFROM ")[1:]:
        m = re.match(r"(\S+)(?: AS (\w+))?", stage)
        stages[m.group(2) or "final"] = (m.group(1), stage)
    check({"runtime", "prebuilt", "build", "final"} <= set(stages),
          "Dockerfile needs the stages runtime, prebuilt, build and a final one")
    runtime = stages.get("runtime", ("", ""))[1]
    check("USER " in runtime and "USER root" not in runtime, "Dockerfile: the runtime stage must run as non-root")
    check("HEALTHCHECK" in runtime, "Dockerfile: the runtime stage needs a healthcheck")
    check("-dev" not in runtime, "Dockerfile: the runtime stage installs -dev packages")
    for name in ("prebuilt", "final"):
        base, body = stages.get(name, ("", ""))
        check(base == "runtime", f"Dockerfile: the {name} stage must start FROM runtime")
        check("USER root" not in body and "apt-get" not in body, f"Dockerfile: the {name} stage adds only the binary")
    # The build stage copies every folder the top-level CMakeLists.txt builds spirl from.
    with open(os.path.join(root, "CMakeLists.txt")) as f:
        folders = re.findall(r"^add_subdirectory\((\w+)\)", f.read(), re.M)
    build = stages.get("build", ("", ""))[1]
    for folder in folders:
        if folder not in ("tests", "bench"):
            check(f"COPY {folder} {folder}" in build,
                  f"Dockerfile: the build stage does not copy {folder}/ (CMakeLists.txt adds it)")
    if binary and os.path.exists(binary):
        libs = re.findall(r"=> (\S+)", subprocess.run(["ldd", binary], capture_output=True, text=True).stdout)
        base = {"libc6", "libgcc-s1", "libstdc++6", "zlib1g"}
        for lib in libs:
            owner = subprocess.run(["dpkg", "-S", lib.replace("/lib/", "/usr/lib/", 1)], capture_output=True, text=True)
            if owner.returncode != 0:
                owner = subprocess.run(["dpkg", "-S", lib], capture_output=True, text=True)
            package = owner.stdout.split(":")[0] if owner.returncode == 0 else ""
            direct = os.path.basename(lib).split(".so")[0] in ("libmujoco", "libprotobuf", "libspdlog", "libfmt", "libzmq")
            if direct and package and package not in base:
                check(package in runtime, f"Dockerfile runtime stage does not install {package} (for {os.path.basename(lib)})")


def main():
    root = sys.argv[1]
    binary = sys.argv[2] if len(sys.argv) > 2 else ""
    check_k8s(root)
    check_compose(root)
    check_dockerfile(root, binary)
    for f in failures:
        print("FAIL:", f)
    print(f"{'FAILED' if failures else 'OK'}: deploy manifests ({len(failures)} problems)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
