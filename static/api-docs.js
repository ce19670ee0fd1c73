// The /api/docs page: renders /api/v1/openapi.json and lets the user try each operation.
// No framework and no CDN: the line has no internet.
"use strict";
(function () {
  const root = document.getElementById("api-operations");
  const el = (tag, attrs, ...children) => {
    const node = document.createElement(tag);
    Object.entries(attrs || {}).forEach(([k, v]) => node.setAttribute(k, v));
    children.forEach((c) => node.append(c));
    return node;
  };
  // A skeleton request body from the schema, so the user edits rather than types.
  const example = (schema, doc, depth) => {
    if (!schema || depth > 6) return null;
    if (schema.$ref) return example(doc.components.schemas[schema.$ref.split("/").pop()], doc, depth + 1);
    if (schema.example !== undefined) return schema.example;
    if (schema.oneOf) return example(schema.oneOf[0], doc, depth + 1);
    const type = Array.isArray(schema.type) ? schema.type.find((t) => t !== "null") : schema.type;
    if (schema.enum) return schema.enum[0];
    if (type === "object") {
      const out = {};
      (schema.required || []).forEach((k) => { out[k] = example(schema.properties[k], doc, depth + 1); });
      return out;
    }
    if (type === "array") {
      if (schema.prefixItems) return schema.prefixItems.map((s) => example(s, doc, depth + 1));
      const n = schema.minItems || 1;
      return Array.from({ length: n }, () => example(schema.items, doc, depth + 1));
    }
    if (type === "number" || type === "integer") return 0;
    if (type === "boolean") return false;
    if (type === "string") return "";
    return null;
  };
  const operation = (doc, path, method, op) => {
    const params = (op.parameters || []).filter((p) => p.in === "path" || p.in === "query");
    const inputs = params.map((p) => {
      const input = el("input", { name: p.name, placeholder: p.name + (p.in === "query" ? " (query)" : "") });
      return [p, input];
    });
    const bodySchema = op.requestBody && op.requestBody.content["application/json"];
    const body = bodySchema
      ? el("textarea", { rows: "8", cols: "80", class: "api-body" })
      : null;
    if (body) body.value = JSON.stringify(example(bodySchema.schema, doc, 0), null, 2);
    const out = el("pre", { class: "api-response" });
    const send = el("button", { type: "button", class: "primary small" }, "Send");
    send.addEventListener("click", async () => {
      let url = path;
      const query = new URLSearchParams();
      inputs.forEach(([p, input]) => {
        if (p.in === "path") url = url.replace("{" + p.name + "}", encodeURIComponent(input.value));
        else if (input.value !== "") query.set(p.name, input.value);
      });
      if ([...query].length) url += "?" + query;
      const headers = { Accept: "application/json" };
      const token = document.getElementById("api-token").value.trim();
      if (token) headers.Authorization = "Bearer " + token;
      else if (method !== "get") headers["X-CSRF-Token"] = document.getElementById("api-csrf").value;
      if (body) headers["Content-Type"] = "application/json";
      out.textContent = "…";
      try {
        const response = await fetch(url, { method: method.toUpperCase(), headers, body: body ? body.value : undefined,
          credentials: token ? "omit" : "same-origin" });
        const text = await response.text();
        let shown = text;
        try { shown = JSON.stringify(JSON.parse(text), null, 2); } catch (_) { /* not JSON */ }
        out.textContent = response.status + " " + response.statusText + "\n\n" + shown;
      } catch (e) {
        out.textContent = "request failed: " + e;
      }
    });
    return el("details", { class: "api-op", "data-op": method.toUpperCase() + " " + path },
      el("summary", {}, el("strong", {}, method.toUpperCase() + " "), el("code", {}, path), " — " + (op.summary || "")),
      el("p", {}, op.description || ""),
      ...inputs.map(([, input]) => input),
      ...(body ? [body] : []),
      send, out);
  };
  fetch("/api/v1/openapi.json").then((r) => r.json()).then((doc) => {
    root.replaceChildren(el("h2", {}, doc.info.title + " " + doc.info.version));
    Object.entries(doc.paths).forEach(([path, item]) => {
      ["get", "post", "put", "patch", "delete"].forEach((method) => {
        if (item[method]) root.append(operation(doc, path, method, item[method]));
      });
    });
  }).catch((e) => { root.textContent = "cannot load the API description: " + e; });
})();
