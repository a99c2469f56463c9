// What the browser test and the page benchmark share: an episode file from `prefmarl rollout`,
// a `prefmarl label-server` on a free port, and headless chromium (Debian's) under Playwright.
import {execFileSync, spawn} from 'node:child_process';
import {createInterface} from 'node:readline';

let chromium;
try {
  ({chromium} = await import('playwright-core'));
} catch (error) {
  console.error('playwright-core is missing (' + error.message + '); run scripts/install-deps.sh, which runs npm ci');
  process.exit(1);
}

export function rollout(cli, args) {
  execFileSync(cli, ['rollout', ...args], {stdio: ['ignore', 'ignore', 'inherit']});
}

// Starts the server with `args` and resolves to {url, process} once it prints its address.
export function startServer(cli, args) {
  const server = spawn(cli, ['label-server', '--port', '0', ...args], {stdio: ['ignore', 'pipe', 'inherit']});
  return new Promise((resolve, reject) => {
    const lines = createInterface({input: server.stdout});
    lines.on('line', (line) => {
      const match = line.match(/serving (http:\/\/\S+)/);
      if (match) resolve({url: match[1], process: server});
    });
    server.on('exit', (code) => reject(new Error('label-server exited with ' + code + ' before serving')));
  });
}

export async function stopServer(server) {
  const exited = new Promise((resolve) => server.process.on('exit', (code, signal) => resolve(code ?? signal)));
  server.process.kill('SIGTERM');
  return exited;
}

export async function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.PREFMARL_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    // The sandbox needs user namespaces, which containers and root often lack.
    args: ['--no-sandbox'],
  });
}
